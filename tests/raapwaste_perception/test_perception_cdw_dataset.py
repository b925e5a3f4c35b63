"""Checks on the real cdw_stacked images; skipped when the folder is absent.

Thresholds sit a little below the measured figures (bench/bench_perception.py) so a
regression shows, not noise: the method is deterministic.
"""

from __future__ import annotations

import pytest

from raapwaste_perception.datasets import cdw_stacked_path, load_cdw_stacked
from raapwaste_perception.evaluation import cdw_classification, cdw_grasps, cdw_segmentation
from raapwaste_perception.segmentation import SegmenterConfig

pytestmark = pytest.mark.skipif(not (cdw_stacked_path() / 'labels').is_dir(),
                                reason=f'cdw_stacked dataset not found at {cdw_stacked_path()}')


@pytest.fixture(scope='module')
def images():
    return load_cdw_stacked()


def test_dataset_has_25_images_92_polygons(images) -> None:
    assert len(images) == 25 and sum(len(d.polygons) for d in images) == 92


def test_segmentation_iou_on_bright_materials(images) -> None:
    s = cdw_segmentation(images, SegmenterConfig(min_area_px=800, min_peak_px=15.0))
    by = s.mean_iou_by_label()
    # rubber is as dark as the belt and is not found by the colour test alone (open issue)
    for label in ('brick', 'concrete', 'wood'):
        assert by[label] > 0.8


def test_four_class_accuracy_held_out(images) -> None:
    c = cdw_classification(images)
    assert c.n_test == 92 and c.accuracy > 0.75


def test_algorithm1_centres_lie_inside_the_pieces(images) -> None:
    g = cdw_grasps(images)
    assert g.centre_inside > 0.95
