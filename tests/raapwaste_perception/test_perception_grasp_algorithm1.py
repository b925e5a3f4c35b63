"""Algorithm 1 (two-finger) and the vacuum grasp on known shapes and on bad input."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from raapwaste_perception.geometry import convex_hull, min_area_rect
from raapwaste_perception.grasp import (
    GraspConfig,
    GraspGenerator,
    GraspRefusal,
    GripperKind,
    algorithm1,
)
from raapwaste_perception.synthetic import rectangle
from raapwaste_robots.loader import load_gripper
from raapwaste_robots.materials import Material

FINGER = load_gripper('finger')


def _rot(points: np.ndarray, yaw: float, shift=(0.0, 0.0)) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return points @ np.array([[c, -s], [s, c]]).T + np.array(shift)


def _angle_diff_half_turn(a: float, b: float) -> float:
    d = (a - b) % math.pi
    return min(d, math.pi - d)


FINGERS = GraspGenerator(GraspConfig(gripper=GripperKind.FINGER, finger=FINGER))


def _grasp(contour, gen: GraspGenerator = FINGERS):
    return gen.generate(contour, object_id=7, material=Material.WOOD, stamp_s=2.5)


@pytest.mark.parametrize('yaw', np.linspace(-math.pi, math.pi, 25))
def test_rectangle_at_any_angle_gives_centre_sides_and_a_closing_axis_across_it(
        yaw: float) -> None:
    contour = _rot(rectangle(0.12, 0.05), yaw, (0.3, -0.1))
    out = _grasp(contour)
    g = out.candidate
    assert g is not None, out
    assert g.position_m[:2] == pytest.approx((0.3, -0.1), abs=1e-9)
    assert g.length_m == pytest.approx(0.12) and g.width_m == pytest.approx(0.05)
    assert g.opening_m == pytest.approx(0.05 + FINGER.preshape_margin_m)
    # the fingers close along the TCP's x axis: across the shorter side
    assert _angle_diff_half_turn(g.yaw_rad, yaw + math.pi / 2) < 1e-9
    assert -math.pi / 2 < g.yaw_rad <= math.pi / 2
    assert g.object_id == 7 and g.stamp_s == 2.5 and g.target_bin == 'bin_wood'


@pytest.mark.parametrize('yaw', [0.0, 0.7, -1.3, math.pi / 2])
def test_the_piece_spans_the_closing_axis_by_its_width_and_the_pads_by_its_length(
        yaw: float) -> None:
    corners = _rot(rectangle(0.12, 0.05), yaw, (0.3, -0.1))
    g = _grasp(corners).candidate
    assert g is not None
    closing = np.array([math.cos(g.yaw_rad), math.sin(g.yaw_rad)])
    along = (corners - np.array(g.position_m[:2])) @ closing
    across = (corners - np.array(g.position_m[:2])) @ np.array([-closing[1], closing[0]])
    assert np.ptp(along) == pytest.approx(0.05) and np.ptp(across) == pytest.approx(0.12)
    assert np.ptp(along) < g.opening_m <= FINGER.opening_max_m


@pytest.mark.parametrize('height_m, tip_z_m', [
    (0.0, FINGER.tip_clearance_m), (math.nan, FINGER.tip_clearance_m),
    (0.03, FINGER.tip_clearance_m), (0.15, 0.5 * (0.15 - FINGER.pad_length_m))])
def test_fingertips_go_low_on_a_flat_piece_and_centre_the_pads_on_a_tall_one(
        height_m: float, tip_z_m: float) -> None:
    g = FINGERS.generate(rectangle(0.1, 0.05), object_id=1, material=Material.STONE,
                         stamp_s=0.0, height_m=height_m).candidate
    assert g is not None and g.position_m[2] == pytest.approx(tip_z_m)


def test_l_shape_rectangle_is_the_bounding_box_of_the_hull() -> None:
    ell = np.array([[0, 0], [0.1, 0], [0.1, 0.02], [0.02, 0.02], [0.02, 0.06], [0, 0.06]])
    res = algorithm1(ell)
    assert res.rect is not None
    assert res.rect.area == pytest.approx(cv2.minAreaRect(ell.astype(np.float32))[1][0]
                                          * cv2.minAreaRect(ell.astype(np.float32))[1][1],
                                          rel=1e-5)
    # rotating calipers may pick a tilted rectangle when it is smaller than the axis box
    assert res.rect.area <= 0.1 * 0.06 + 1e-12


def test_triangle_has_a_side_on_a_hull_edge() -> None:
    tri = np.array([[0.0, 0.0], [0.08, 0.0], [0.02, 0.05]])
    rect = algorithm1(tri).rect
    assert rect is not None
    # for an acute triangle every edge gives base x height = twice its area
    assert rect.area == pytest.approx(0.08 * 0.05)
    edges = np.roll(tri, -1, axis=0) - tri
    dirs = np.arctan2(edges[:, 1], edges[:, 0])
    assert min(min(_angle_diff_half_turn(rect.yaw_rad, d),
                   _angle_diff_half_turn(rect.yaw_rad + math.pi / 2, d)) for d in dirs) < 1e-9


@pytest.mark.parametrize('seed', range(10))
def test_noisy_contours_match_opencv_min_area_rect(seed: int) -> None:
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0, 2 * math.pi, 60))
    r = 0.04 * (1 + 0.3 * rng.uniform(-1, 1, 60))
    pts = np.stack([r * np.cos(ang) * 1.8, r * np.sin(ang)], axis=1)
    pts = _rot(pts, rng.uniform(-3, 3), (1.0, 0.2)) + rng.normal(0, 1e-3, pts.shape)
    ours = min_area_rect(convex_hull(pts))
    (cx, cy), (w, h), _ = cv2.minAreaRect(pts.astype(np.float32))
    assert ours.area == pytest.approx(w * h, rel=1e-4)
    assert ours.center == pytest.approx((cx, cy), abs=1e-5)
    assert ours.length == pytest.approx(max(w, h), rel=1e-4)


def test_too_wide_and_too_small_are_refused_with_reasons() -> None:
    fits = FINGER.opening_max_m - FINGER.preshape_margin_m
    assert _grasp(rectangle(0.2, fits - 1e-3)).candidate is not None
    wide = _grasp(rectangle(0.2, fits + 1e-3))
    assert wide.candidate is None and wide.refusal is GraspRefusal.TOO_WIDE
    assert f'stroke {FINGER.opening_max_m} m' in wide.detail
    small = _grasp(rectangle(0.02, 0.01))
    assert small.refusal is GraspRefusal.TOO_SMALL


@pytest.mark.parametrize('contour, reason', [
    ([], GraspRefusal.EMPTY_CONTOUR),
    (np.zeros((0, 2)), GraspRefusal.EMPTY_CONTOUR),
    ([[1.0, 2.0, 3.0]], GraspRefusal.EMPTY_CONTOUR),
    ('not a contour', GraspRefusal.EMPTY_CONTOUR),
    ([[0, 0], [0.1, 0]], GraspRefusal.DEGENERATE),
    ([[0, 0], [0.05, 0], [0.1, 0]], GraspRefusal.DEGENERATE),
    ([[0, 0], [0, 0], [0, 0], [0, 0]], GraspRefusal.DEGENERATE),
    ([[0, 0], [0.1, 0.05], [0.1, 0], [0, 0.05]], GraspRefusal.SELF_INTERSECTING),
    ([[0, 0], [0.1, 0], [np.nan, 0.05], [0, 0.05]], GraspRefusal.NON_FINITE),
    ([[0, 0], [0.1, 0], [np.inf, 0.05], [0, 0.05]], GraspRefusal.NON_FINITE),
])
def test_bad_contours_answer_with_a_reason(contour, reason: GraspRefusal) -> None:
    for gripper in GripperKind:
        out = _grasp(contour, GraspGenerator(GraspConfig(gripper=gripper, finger=FINGER)))
        assert out.candidate is None and out.refusal is reason


def test_bad_stamp_is_refused() -> None:
    out = FINGERS.generate(rectangle(0.1, 0.05), object_id=1, material=Material.STONE,
                           stamp_s=float('nan'))
    assert out.refusal is GraspRefusal.BAD_STAMP


def test_opencv_contour_layout_is_accepted() -> None:
    c = (_rot(rectangle(0.1, 0.04), 0.4) * 1000).astype(np.int32).reshape(-1, 1, 2)
    res = algorithm1(c)
    assert res.rect is not None and res.rect.width == pytest.approx(40, abs=1.5)


def test_vacuum_goes_to_centroid_at_fixed_height_perpendicular() -> None:
    gen = GraspGenerator(GraspConfig(gripper=GripperKind.VACUUM, vacuum_height_m=0.03))
    g = _grasp(_rot(rectangle(0.2, 0.12), 0.3, (0.5, 0.0)), gen).candidate
    assert g is not None
    assert g.position_m == pytest.approx((0.5, 0.0, 0.03), abs=1e-9)
    assert g.yaw_rad == 0.0 and g.opening_m == 0.0 and g.gripper is GripperKind.VACUUM


@pytest.mark.parametrize('height_m, z_m', [(0.012, 0.008), (0.15, 0.146), (0.0, 0.03),
                                            (-1.0, 0.03), (math.nan, 0.03), (0.003, 0.03)])
def test_vacuum_goes_just_below_a_known_top_else_to_the_fixed_height(height_m: float,
                                                                     z_m: float) -> None:
    gen = GraspGenerator(GraspConfig(gripper=GripperKind.VACUUM, vacuum_height_m=0.03,
                                     vacuum_press_m=0.004))
    g = gen.generate(_rot(rectangle(0.2, 0.12), 0.3, (0.5, 0.0)), object_id=1,
                     material=Material.STONE, stamp_s=0.0, height_m=height_m).candidate
    assert g is not None and g.position_m[2] == pytest.approx(z_m, abs=1e-9)


def test_vacuum_on_a_concave_piece_stays_on_the_material() -> None:
    # a thin C shape: its centroid lies in the gap
    c_shape = np.array([[0, 0], [0.1, 0], [0.1, 0.01], [0.01, 0.01], [0.01, 0.09],
                        [0.1, 0.09], [0.1, 0.1], [0, 0.1]])
    gen = GraspGenerator(GraspConfig(gripper=GripperKind.VACUUM))
    g = _grasp(c_shape, gen).candidate
    assert g is not None
    assert cv2.pointPolygonTest(c_shape.astype(np.float32), g.position_m[:2], False) >= 0


def test_unknown_material_goes_to_the_default_bin() -> None:
    g = FINGERS.generate(rectangle(0.1, 0.05), object_id=1, material=Material.UNKNOWN,
                         stamp_s=0.0).candidate
    assert g is not None and g.target_bin == 'bin_reject'


def test_generate_many_counts_refusals() -> None:
    class D:
        def __init__(self, contour):
            self.object_id, self.material, self.stamp_s = 1, Material.WOOD, 0.0
            self.contour_m = contour
    dets = [D(rectangle(0.1, 0.05)), D([]), D(rectangle(0.2, 0.18))]
    cands, refused = FINGERS.generate_many(dets)
    assert len(cands) == 1
    assert refused == {GraspRefusal.EMPTY_CONTOUR: 1, GraspRefusal.TOO_WIDE: 1}


@pytest.mark.parametrize('kwargs', [{'vacuum_height_m': 2.0}, {'min_size_m': -1.0},
                                    {'vacuum_press_m': float('nan')}])
def test_bad_config_raises_value_error_naming_the_parameter(kwargs) -> None:
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        GraspConfig(**kwargs)


def test_a_finger_config_without_the_finger_model_is_refused() -> None:
    with pytest.raises(ValueError, match='finger'):
        GraspConfig(gripper=GripperKind.FINGER)
    with pytest.raises(ValueError, match='finger'):
        GraspConfig(gripper=GripperKind.FINGER, finger=load_gripper('vacuum'))
