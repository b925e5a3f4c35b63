"""The parallel gripper's rule, without physics: the section the pads squeeze and why not."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from raapwaste_robots.loader import load_gripper
from raapwaste_robots.materials import Material
from raapwaste_sim.events import ObjectSnapshot
from raapwaste_sim.gripper import pad_contact, squeeze_refusal

FINGER = load_gripper('finger')  # pads 20 mm wide, 50 mm long


def _box(size_m: tuple[float, float, float], centre_m: tuple[float, float, float],
         yaw_rad: float = 0.0) -> ObjectSnapshot:
    half = np.array(size_m) / 2.0
    vertices = np.array(list(itertools.product(*[(-h, h) for h in half])))
    pose = np.eye(4)
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = centre_m
    return ObjectSnapshot(1, Material.STONE, pose, vertices)


def _tcp_down(x_m: float, y_m: float, z_m: float) -> np.ndarray:
    """Tool pointing down (TCP z = -conveyor z), TCP x along the conveyor's x."""
    pose = np.diag([1.0, -1.0, -1.0, 1.0])
    pose[:3, 3] = (x_m, y_m, z_m)
    return pose


def test_a_box_whose_corners_lie_outside_the_pads_still_meets_them() -> None:
    # 60 x 30 x 40 mm: every corner is 15 mm across, outside the 10 mm half width of the pads
    piece = _box((0.06, 0.03, 0.04), (0.0, 0.0, 0.02))
    contact = pad_contact(_tcp_down(0.0, 0.0, 0.005), piece, FINGER)
    assert contact is not None
    assert (contact.low_m, contact.high_m) == (pytest.approx(-0.03), pytest.approx(0.03))
    assert squeeze_refusal(contact, 0.08, FINGER) == ''


def test_the_section_is_the_pads_slab_of_a_turned_piece() -> None:
    # turned 45 deg: across the 20 mm slab the square's section is wider than its side
    piece = _box((0.04, 0.04, 0.03), (0.0, 0.0, 0.015), yaw_rad=np.pi / 4)
    contact = pad_contact(_tcp_down(0.0, 0.0, 0.005), piece, FINGER)
    assert contact is not None
    diagonal = 0.04 * np.sqrt(2.0)
    assert contact.width_m == pytest.approx(diagonal, abs=1e-9)


def test_a_piece_above_or_beside_the_pads_is_not_between_them() -> None:
    piece = _box((0.05, 0.05, 0.03), (0.0, 0.0, 0.015))
    assert pad_contact(_tcp_down(0.0, 0.0, 0.04), piece, FINGER) is None  # tips above its top
    assert pad_contact(_tcp_down(0.0, 0.06, 0.005), piece, FINGER) is None  # 60 mm to the side


@pytest.mark.parametrize('opening_m, y_m, words', [
    (0.08, 0.0, ''),
    (0.04, 0.0, 'came down on the piece'),
    (0.08, 0.025, 'beside the pads'),
])
def test_what_stops_a_squeeze(opening_m: float, y_m: float, words: str) -> None:
    piece = _box((0.06, 0.08, 0.03), (0.0, 0.0, 0.015))
    contact = pad_contact(_tcp_down(0.0, y_m, 0.005), piece, FINGER)
    assert contact is not None
    why = squeeze_refusal(contact, opening_m, FINGER)
    assert (why == '') if not words else (words in why), why


def test_a_tall_piece_held_below_its_centre_turns_out() -> None:
    piece = _box((0.05, 0.05, 0.15), (0.0, 0.0, 0.075))
    contact = pad_contact(_tcp_down(0.0, 0.0, 0.005), piece, FINGER)  # pads 5..55 mm only
    assert contact is not None
    assert 'above the pads' in squeeze_refusal(contact, 0.08, FINGER)
    centred = pad_contact(_tcp_down(0.0, 0.0, FINGER.finger_tip_height_m(0.15)), piece, FINGER)
    assert centred is not None and squeeze_refusal(centred, 0.08, FINGER) == ''
