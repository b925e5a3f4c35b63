"""Helpers shared by 4-axis robots (x, y, z, rotation about z): delta, gantry, SCARA-like.

Their tool always points straight down (tool z along -z of the base frame) and turns about z.
A requested pose tilted by no more than ``max_tool_tilt_rad`` (YAML ``workspace``) is accepted
and solved with the tool straight down at the same yaw, so grasp poses with a tiny numerical
tilt are not lost; a larger tilt is ``ORIENTATION_NOT_ALLOWED``.
"""

from __future__ import annotations

import math

import numpy as np

from raapwaste_robots.model import FloatArray
from raapwaste_robots.transforms import Affine12

FLIP_X = np.diag([1.0, -1.0, -1.0, 1.0])
"""Rx(pi): a frame z up turned into a tool frame z down."""


def down_pose(x: float, y: float, z: float, yaw: float) -> FloatArray:
    """``base_T_flange`` with the flange at (x, y, z), z axis straight down, x at ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0, x], [s, -c, 0.0, y], [0.0, 0.0, -1.0, z],
                     [0.0, 0.0, 0.0, 1.0]])


def split_down_pose(base_T_flange: FloatArray) -> tuple[float, float, float, float, float]:
    """(x, y, z, yaw, tilt) of a flange pose; yaw of its x axis about the base z, tilt in rad."""
    return split_down_pose12([v for row in base_T_flange[:3].tolist() for v in row])


def split_down_pose12(base_T_flange12: Affine12) -> tuple[float, float, float, float, float]:
    """:func:`split_down_pose` of a pose in the 12-float format."""
    r00, _, r02, x, r10, _, r12, y, _, _, r22, z = base_T_flange12
    tilt = math.atan2(math.hypot(r02, r12), -r22)
    return x, y, z, math.atan2(r10, r00), tilt
