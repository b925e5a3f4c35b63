"""Checks on the real cdw_stacked images; skipped when the folder is absent.

Thresholds sit a little below the measured figures (bench/bench_perception.py) so a
regression shows, not noise: the method is deterministic.
"""

from __future__ import annotations

import pytest

from raapwaste_perception.config import read_ros_params, segmenter_config
from raapwaste_perception.datasets import cdw_stacked_path, load_cdw_stacked
from raapwaste_perception.evaluation import cdw_classification, cdw_grasps, cdw_segmentation
from raapwaste_runtime.paths import CONFIG_DIR

pytestmark = pytest.mark.skipif(not (cdw_stacked_path() / 'labels').is_dir(),
                                reason=f'cdw_stacked dataset not found at {cdw_stacked_path()}')


@pytest.fixture(scope='module')
def images():
    return load_cdw_stacked()


def test_dataset_has_25_images_92_polygons(images) -> None:
    assert len(images) == 25 and sum(len(d.polygons) for d in images) == 92


def test_segmentation_iou_on_bright_materials(images) -> None:
    cfg = segmenter_config(read_ros_params(CONFIG_DIR / 'perception_cdw.yaml',
                                           'raapwaste_perception'))
    s = cdw_segmentation(images, cfg)
    by = s.mean_iou_by_label()
    # measured 0.88 / 0.81 / 0.86; rubber (0.19) is as dark as the belt (open in issue 16)
    for label in ('brick', 'concrete', 'wood'):
        assert by[label] > 0.8
    assert s.false_per_image < 1.0


@pytest.mark.slow
def test_four_class_accuracy_by_grouped_cross_validation() -> None:
    c = cdw_classification(augment=2)
    assert c.n == 92 and c.accuracy > 0.8  # 88.0 % with 4 augmented copies


def test_algorithm1_centres_lie_inside_the_pieces(images) -> None:
    g = cdw_grasps(images)
    assert g.centre_inside > 0.95
    assert {s.gripper for s in g.grippers} == {'finger', 'vacuum'}
    assert all(0.0 <= s.can_take <= 1.0 for s in g.grippers)
