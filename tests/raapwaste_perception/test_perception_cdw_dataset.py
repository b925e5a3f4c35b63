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


@pytest.fixture(scope='module')
def segmentation(images):
    cfg = segmenter_config(read_ros_params(CONFIG_DIR / 'perception_cdw.yaml',
                                           'raapwaste_perception'))
    return cdw_segmentation(images, cfg)


def test_segmentation_iou_on_every_material(segmentation) -> None:
    by = segmentation.mean_iou_by_label()
    # measured brick 0.89, concrete 0.83, wood 0.89, and rubber 0.73 (dark on the dark belt,
    # found by its texture)
    for label in ('brick', 'concrete', 'wood'):
        assert by[label] > 0.8
    assert by['rubber'] > 0.68
    assert segmentation.mean_iou > 0.82
    assert segmentation.false_per_image < 0.5  # measured 0.32


def test_real_touching_pieces_are_split(segmentation) -> None:
    n, iou = segmentation.touching()
    assert n == 10 and iou > 0.72  # measured 0.785 (0.61 before the dark-piece cues)


@pytest.mark.slow
def test_four_class_accuracy_by_grouped_cross_validation() -> None:
    c = cdw_classification(augment=2)
    assert c.n == 92 and c.accuracy > 0.8  # 88.0 % with 4 augmented copies


def test_algorithm1_centres_lie_inside_the_pieces(images) -> None:
    g = cdw_grasps(images)
    assert g.centre_inside > 0.95
    assert {s.gripper for s in g.grippers} == {'finger', 'vacuum'}
    assert all(0.0 <= s.can_take <= 1.0 for s in g.grippers)
