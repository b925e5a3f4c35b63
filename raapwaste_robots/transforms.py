"""Small rigid-transform helpers shared by the robot models.

Kinematics run thousands of times per scheduling decision, so the hot paths work on plain
Python floats (a 4x4 product in floats beats a numpy call of the same size); numpy is used at
the API boundary only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from raapwaste_robots.model import FloatArray

ORTHONORMAL_TOL = 1e-6
"""Largest deviation of R^T R from identity still accepted as a rotation."""


def rpy_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """Rotation matrix of fixed-axis roll, pitch, yaw (URDF convention: Rz(y) Ry(p) Rx(r))."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def make_transform(xyz: Sequence[float] | FloatArray,
                   rpy: Sequence[float] | FloatArray = (0.0, 0.0, 0.0)) -> FloatArray:
    """4x4 homogeneous transform from a translation (m) and URDF roll-pitch-yaw (rad)."""
    out = np.eye(4)
    out[:3, :3] = rpy_matrix(float(rpy[0]), float(rpy[1]), float(rpy[2]))
    out[:3, 3] = [float(v) for v in xyz]
    return out


def inverse(a_T_b: FloatArray) -> FloatArray:
    """Inverse of a rigid transform (``b_T_a``)."""
    out = np.eye(4)
    rot_t = a_T_b[:3, :3].T
    out[:3, :3] = rot_t
    out[:3, 3] = -rot_t @ a_T_b[:3, 3]
    return out


def rot_z(angle: float) -> FloatArray:
    """4x4 rotation about z."""
    c, s = math.cos(angle), math.sin(angle)
    out = np.eye(4)
    out[0, 0], out[0, 1], out[1, 0], out[1, 1] = c, -s, s, c
    return out


Affine12 = list[float]
"""A rigid transform as the 12 floats of its top 3x4 block, row-major (hot-path format)."""


def is_valid_pose(pose: object) -> bool:
    """True for a finite 4x4 rigid transform (orthonormal, det +1, last row 0 0 0 1)."""
    return valid_pose12(pose) is not None


def valid_pose12(pose: object) -> Affine12 | None:
    """The top 3x4 block of ``pose`` as 12 floats when it is a valid pose (see
    :func:`is_valid_pose`), else None: one conversion serves the check and the hot path."""
    if not isinstance(pose, np.ndarray) or pose.shape != (4, 4):
        return None
    # Plain floats: ~4x faster than the numpy checks at this size, and IK calls it every time.
    (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), last = pose.tolist()
    if not math.isfinite(r00 + r01 + r02 + r10 + r11 + r12 + r20 + r21 + r22 + px + py + pz):
        return None
    tol = ORTHONORMAL_TOL
    if (abs(last[0]) > tol or abs(last[1]) > tol or abs(last[2]) > tol
            or abs(last[3] - 1.0) > tol):
        return None
    if (abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0) > tol
            or abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0) > tol
            or abs(r02 * r02 + r12 * r12 + r22 * r22 - 1.0) > tol
            or abs(r00 * r01 + r10 * r11 + r20 * r21) > tol
            or abs(r00 * r02 + r10 * r12 + r20 * r22) > tol
            or abs(r01 * r02 + r11 * r12 + r21 * r22) > tol
            # det = (col0 x col1) . col2 must be +1 (a reflection is not a pose).
            or abs((r10 * r21 - r20 * r11) * r02 + (r20 * r01 - r00 * r21) * r12
                   + (r00 * r11 - r10 * r01) * r22 - 1.0) > tol):
        return None
    return [r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz]


def rotation_angle_between(rot_a: FloatArray, rot_b: FloatArray) -> float:
    """Angle (rad) of the rotation taking ``rot_a`` to ``rot_b``; robust near 0 and pi."""
    rel = rot_a.T @ rot_b
    # atan2 of (|axis part|, cos part) stays accurate at small angles, unlike acos of the trace.
    sin_part = 0.5 * math.sqrt(
        (rel[2, 1] - rel[1, 2]) ** 2 + (rel[0, 2] - rel[2, 0]) ** 2 + (rel[1, 0] - rel[0, 1]) ** 2)
    cos_part = 0.5 * (rel[0, 0] + rel[1, 1] + rel[2, 2] - 1.0)
    return math.atan2(sin_part, cos_part)


def pose_error(a: FloatArray, b: FloatArray) -> tuple[float, float]:
    """(position error in m, orientation error in rad) between two poses."""
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), rotation_angle_between(a[:3, :3], b[:3, :3])


def tool_tilt(rot: FloatArray) -> float:
    """Angle (rad) between the tool's z axis and straight down (-z of the reference frame)."""
    # atan2 keeps full precision for tiny tilts, where acos(1 - e) loses half the digits.
    return math.atan2(math.hypot(float(rot[0, 2]), float(rot[1, 2])), -float(rot[2, 2]))


def wrap_to_pi(angle: float) -> float:
    """Angle wrapped into [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def to_affine12(pose: FloatArray) -> Affine12:
    """The top 3x4 block of a 4x4 transform as 12 floats."""
    return [float(v) for v in pose[:3].reshape(12)]


def from_affine12(pose: Affine12) -> FloatArray:
    """The 4x4 transform of 12 floats."""
    return np.array([pose[0:4], pose[4:8], pose[8:12], [0.0, 0.0, 0.0, 1.0]])


def compose12(a: Affine12, b: Affine12) -> Affine12:
    """``a @ b`` for two rigid transforms in the 12-float format."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11 = b
    return [a0 * b0 + a1 * b4 + a2 * b8, a0 * b1 + a1 * b5 + a2 * b9,
            a0 * b2 + a1 * b6 + a2 * b10, a0 * b3 + a1 * b7 + a2 * b11 + a3,
            a4 * b0 + a5 * b4 + a6 * b8, a4 * b1 + a5 * b5 + a6 * b9,
            a4 * b2 + a5 * b6 + a6 * b10, a4 * b3 + a5 * b7 + a6 * b11 + a7,
            a8 * b0 + a9 * b4 + a10 * b8, a8 * b1 + a9 * b5 + a10 * b9,
            a8 * b2 + a9 * b6 + a10 * b10, a8 * b3 + a9 * b7 + a10 * b11 + a11]
