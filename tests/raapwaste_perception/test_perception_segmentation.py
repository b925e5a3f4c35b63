"""Segmentation of synthetic belt images drawn with OpenCV."""

from __future__ import annotations

import dataclasses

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


def _dim_edged_belt(seed: int) -> np.ndarray:
    """A belt whose light falls off towards its left edge, 20 grey levels below its middle."""
    img = _belt(seed=seed).astype(np.float32)
    img[:, :60] -= np.linspace(20, 0, 60, dtype=np.float32)[None, :, None]
    return np.clip(img, 0, 255).astype(np.uint8)


def test_a_followed_belt_learns_its_falloff_while_pieces_pass() -> None:
    bg = BeltBackground()
    for k in range(30):
        img = _dim_edged_belt(seed=k)
        cv2.circle(img, ((20 + 25 * k) % 320, 120), 20, (220, 220, 220), -1)  # passing
        bg.follow(img, step=2)
    assert bg.model is not None
    truth = _dim_edged_belt(seed=99).astype(np.int16)
    # the belt's grain (sd 3) and the pieces' pull: a few grey levels off, the falloff learned
    assert np.abs(bg.model[:, :, 0].astype(np.int16) - truth[:, :, 0]).mean() < 4.0
    assert int(bg.model[:, 5].mean()) < 25


def test_a_followed_belt_keeps_the_dim_edge_out_of_the_pieces() -> None:
    cfg = SegmenterConfig(dark_threshold=12.0, dark_open_px=11)
    frames = [_dim_edged_belt(seed=k) for k in range(20)]
    img = frames[-1].copy()
    cv2.rectangle(img, (150, 80), (230, 160), (20, 20, 20), -1)  # rubber: 20 darker
    alone = BeltSegmenter(cfg).segment(img).instances
    assert len(alone) == 2  # the piece, and the dim edge read as a dark piece
    following = BeltSegmenter(dataclasses.replace(cfg, belt_step=2))
    for frame in frames[:-1]:
        following.segment(frame)
    found = following.segment(img).instances
    assert len(found) == 1 and found[0].bbox[0] >= 140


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
    with pytest.raises(ValueError, match='split_ratio'):
        SegmenterConfig(split_ratio=1.0)


def _rough(shape: tuple[int, int], mean: float, sd: float, seed: int) -> np.ndarray:
    """A dark, rough surface (rubber): the belt's mean grey, blotchy grain of ``sd``."""
    rng = np.random.default_rng(seed)
    grain = cv2.GaussianBlur(rng.normal(0, 1, shape).astype(np.float32), (0, 0), 1.5)
    grain *= sd / max(float(grain.std()), 1e-6)
    return np.clip(mean + grain, 0, 255).astype(np.uint8)[..., None].repeat(3, axis=2)


def test_a_dark_piece_on_a_dark_belt_is_found_by_its_texture() -> None:
    img = _belt(seed=3)  # mean 40, sd 3 per pixel: the belt's own grain is fine and faint
    # rubber: a little darker than the belt (too little for the dark cue), and rough
    img[80:160, 100:220] = _rough((80, 120), 36.0, 12.0, seed=4)
    assert BeltSegmenter(SegmenterConfig(dark_threshold=8)).segment(img).instances == ()
    res = BeltSegmenter(SegmenterConfig(texture_threshold=2.0)).segment(img)
    assert len(res.instances) == 1
    truth = np.zeros(img.shape[:2], bool)
    truth[80:160, 100:220] = True
    found = res.instances[0].full_mask(img.shape[:2])
    assert (truth & found).sum() / (truth | found).sum() >= 0.8


def test_touching_pieces_of_different_size_are_split_at_the_neck() -> None:
    # a brick-sized and a smaller rectangle touching corner to side, as pieces lie on a belt
    img = _belt(seed=5)
    big = cv2.boxPoints(((100, 120), (110, 60), 20)).astype(np.int32)
    small = cv2.boxPoints(((188, 128), (60, 50), -10)).astype(np.int32)
    cv2.fillPoly(img, [big], (90, 110, 170))
    cv2.fillPoly(img, [small], (180, 180, 175))
    merged = BeltSegmenter(SegmenterConfig(split_touching=False)).segment(img)
    assert len(merged.instances) == 1
    split = BeltSegmenter(SegmenterConfig()).segment(img)
    assert len(split.instances) == 2


@pytest.mark.parametrize('gains', [(0.6, 0.8, 1.2), (1.4, 1.4, 1.4), (0.5, 0.5, 0.5)])
def test_a_colour_cast_does_not_change_the_segmentation(gains) -> None:
    img = _belt(seed=6)
    cv2.rectangle(img, (20, 30), (80, 70), (130, 130, 130), -1)
    cv2.circle(img, (200, 120), 30, (40, 90, 150), -1)
    cast = np.clip(img * np.array(gains), 0, 255).astype(np.uint8)
    seg = BeltSegmenter(SegmenterConfig(diff_threshold=40.0))
    plain = sorted(i.area_px for i in seg.segment(img).instances)
    under = sorted(i.area_px for i in seg.segment(cast).instances)
    assert len(plain) == len(under) == 2
    assert under == pytest.approx(plain, rel=0.05)


def test_a_working_scale_gives_masks_in_frame_pixels() -> None:
    img = _belt(480, 640, seed=7)
    cv2.rectangle(img, (100, 100), (259, 199), (200, 200, 200), -1)
    res = BeltSegmenter(SegmenterConfig(work_scale=0.5)).segment(img)
    assert len(res.instances) == 1
    inst = res.instances[0]
    assert inst.area_px == pytest.approx(160 * 100, rel=0.08)
    assert inst.centroid_px == pytest.approx((179.5, 149.5), abs=2.0)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum()) / max(float((a | b).sum()), 1.0)


def test_texture_is_measured_against_the_local_light() -> None:
    # the left half of the view gets half the light: the belt there is dimmer and so is its
    # grain, and so is a rough dark piece lying in it
    img = _belt(seed=6).astype(np.float32)
    img[60:140, 30:150] = _rough((80, 120), 36.0, 12.0, seed=7)
    img[:, :160] *= 0.5
    img = img.astype(np.uint8)
    res = BeltSegmenter(SegmenterConfig(texture_threshold=2.0)).segment(img)
    assert len(res.instances) == 1
    truth = np.zeros(img.shape[:2], bool)
    truth[60:140, 30:150] = True
    assert _iou(truth, res.instances[0].full_mask(img.shape[:2])) >= 0.8


def test_a_lighter_scuffed_patch_of_belt_is_no_piece() -> None:
    img = _belt(seed=8)
    img[60:180, 40:280] = _rough((120, 240), 56.0, 12.0, seed=9)  # lighter and rough
    # min_area_px: a sliver along the patch's edge, where the window is half belt, is left
    cfg = SegmenterConfig(texture_threshold=2.0, min_area_px=300)
    assert BeltSegmenter(cfg).segment(img).instances == ()
    found = BeltSegmenter(dataclasses.replace(cfg, texture_max_rise=255.0)).segment(img)
    assert found.instances  # without the test of its grey, its texture makes pieces


def test_the_texture_at_a_bright_piece_s_edge_does_not_widen_it() -> None:
    img = _belt(seed=10)
    cv2.rectangle(img, (40, 60), (140, 180), (200, 200, 200), -1)
    cv2.rectangle(img, (152, 60), (252, 180), (170, 190, 210), -1)  # 11 px of belt between
    truth = [np.zeros(img.shape[:2], bool) for _ in range(2)]
    truth[0][60:181, 40:141] = True
    truth[1][60:181, 152:253] = True
    cfg = SegmenterConfig(texture_threshold=2.0, dark_close_px=21)
    found = BeltSegmenter(cfg).segment(img).instances
    masks = sorted((i.full_mask(img.shape[:2]) for i in found),
                   key=lambda m: float(np.nonzero(m)[1].mean()))
    assert len(masks) == 2
    assert min(_iou(t, m) for t, m in zip(truth, masks)) >= 0.95
    # without the test of the window's grey, the texture of both edges joins the pieces
    joined = BeltSegmenter(dataclasses.replace(cfg, texture_max_rise=255.0)).segment(img)
    assert len(joined.instances) == 1
