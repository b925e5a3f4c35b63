"""Segmentation of synthetic belt images drawn with OpenCV."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from raapwaste_perception.segmentation import (
    BeltBackground,
    BeltSegmenter,
    DropReason,
    SegmenterConfig,
)


def _belt(h: int = 240, w: int = 320, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(40 + rng.normal(0, 3, (h, w, 3)), 0, 255).astype(np.uint8)


def test_separate_objects_each_give_one_instance() -> None:
    img = _belt()
    cv2.rectangle(img, (20, 30), (80, 70), (200, 200, 200), -1)
    cv2.circle(img, (200, 120), 30, (40, 120, 200), -1)
    res = BeltSegmenter().segment(img)
    assert len(res.instances) == 2
    areas = sorted(i.area_px for i in res.instances)
    assert areas[0] == pytest.approx(61 * 41, rel=0.1)
    assert areas[1] == pytest.approx(np.pi * 30 ** 2, rel=0.1)


def test_touching_discs_are_separated_by_the_watershed() -> None:
    img = _belt()
    cv2.circle(img, (120, 120), 35, (180, 180, 180), -1)
    cv2.circle(img, (180, 120), 35, (180, 180, 180), -1)  # overlapping by 10 px
    merged = BeltSegmenter(SegmenterConfig(split_touching=False)).segment(img)
    split = BeltSegmenter().segment(img)
    assert len(merged.instances) == 1
    assert len(split.instances) == 2
    xs = sorted(i.centroid_px[0] for i in split.instances)
    assert xs == pytest.approx([118, 182], abs=4)


def test_a_rectangle_is_not_split() -> None:
    img = _belt()
    box = cv2.boxPoints(((160, 120), (200, 40), 30)).astype(np.int32)
    cv2.fillPoly(img, [box], (60, 120, 190))
    assert len(BeltSegmenter().segment(img).instances) == 1


def test_specks_are_dropped_and_counted() -> None:
    img = _belt()
    cv2.rectangle(img, (100, 100), (106, 106), (255, 255, 255), -1)  # 49 px < min area
    cv2.rectangle(img, (150, 50), (250, 150), (255, 255, 255), -1)
    res = BeltSegmenter(SegmenterConfig(open_px=1, min_area_px=150)).segment(img)
    assert len(res.instances) == 1
    assert res.dropped[DropReason.TOO_SMALL] == 1


def test_border_touching_objects_are_flagged() -> None:
    img = _belt()
    cv2.rectangle(img, (0, 50), (40, 100), (200, 200, 200), -1)
    cv2.rectangle(img, (150, 50), (200, 100), (200, 200, 200), -1)
    flags = sorted(i.touches_border for i in BeltSegmenter().segment(img).instances)
    assert flags == [False, True]


def test_learned_background_removes_a_fixed_bright_mark() -> None:
    belts = [_belt(seed=s) for s in range(5)]
    for b in belts:
        cv2.line(b, (0, 200), (319, 200), (140, 140, 140), 3)  # a seam on the belt
    bg = BeltBackground(history=5)
    bg.learn(belts)
    img = belts[0].copy()
    cv2.circle(img, (100, 100), 25, (200, 200, 200), -1)
    assert len(BeltSegmenter(background=bg).segment(img).instances) == 1
    assert len(BeltSegmenter().segment(img).instances) == 2


def test_running_median_background_learns_the_belt_while_objects_pass() -> None:
    bg = BeltBackground(history=5)
    for k in range(5):
        img = _belt(seed=k)
        cv2.circle(img, (40 + 60 * k, 100), 20, (220, 220, 220), -1)
        bg.update(img)
    assert bg.model is not None and int(bg.model[100, 40:280].max()) < 60


def test_dark_objects_need_the_dark_threshold() -> None:
    img = np.full((240, 320, 3), 60, np.uint8)
    cv2.rectangle(img, (100, 80), (200, 160), (45, 45, 45), -1)  # rubber: 15 darker
    assert BeltSegmenter().segment(img).instances == ()
    res = BeltSegmenter(SegmenterConfig(dark_threshold=8)).segment(img)
    assert len(res.instances) == 1


@pytest.mark.parametrize('bad', [np.zeros((0, 0, 3), np.uint8), np.zeros((10, 10), np.uint8),
                                 np.zeros((10, 10, 3), np.float32)])
def test_bad_images_are_counted_not_raised(bad) -> None:
    res = BeltSegmenter().segment(bad)
    assert res.instances == () and res.dropped[DropReason.BAD_IMAGE] == 1


def test_empty_belt_gives_no_instances() -> None:
    assert BeltSegmenter().segment(_belt()).instances == ()


def test_bad_config_raises_naming_the_parameter() -> None:
    with pytest.raises(ValueError, match='peak_ratio'):
        SegmenterConfig(peak_ratio=0.0)
