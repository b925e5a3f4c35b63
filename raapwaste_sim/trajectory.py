"""Trajectory records and their interpolation, as ros2_control's joint_trajectory_controller does.

Between two points the interpolant depends on what both points give: positions only → linear,
positions and velocities → cubic Hermite, positions, velocities and accelerations → quintic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TrajectoryPoint:
    """One waypoint, arrays ordered as the goal's ``joint_names``.

    Attributes:
        positions: rad or m.
        time_from_start_s: Time of this point after the trajectory's start time.
        velocities: Optional, per s.
        accelerations: Optional, per s²; only used when velocities are given too.
    """

    positions: tuple[float, ...]
    time_from_start_s: float
    velocities: tuple[float, ...] | None = None
    accelerations: tuple[float, ...] | None = None


@dataclass(frozen=True)
class JointState:
    """Sampled state of the controlled joints, in the controller's joint order."""

    positions: FloatArray
    velocities: FloatArray
    accelerations: FloatArray


def sample_segment(t_s: float, duration_s: float, start: JointState, end: JointState,
                   order: int) -> JointState:
    """Sample the interpolant from ``start`` (at 0) to ``end`` (at ``duration_s``) at ``t_s``.

    Args:
        t_s: Time since the segment start, clipped to [0, duration_s].
        duration_s: Segment duration; ≤ 0 returns ``end``.
        start: State at the segment start.
        end: State at the segment end.
        order: 1 linear, 3 cubic, 5 quintic.

    Returns:
        Positions, velocities and accelerations at ``t_s``.
    """
    if duration_s <= 0.0:
        return end
    t = min(max(t_s, 0.0), duration_s)
    p0, p1 = start.positions, end.positions
    if order == 1:
        vel = (p1 - p0) / duration_s
        return JointState(p0 + vel * t, vel, np.zeros_like(p0))
    v0, v1 = start.velocities, end.velocities
    if order == 3:
        a0, a1 = np.zeros_like(p0), np.zeros_like(p0)
    else:
        a0, a1 = start.accelerations, end.accelerations
    coeffs = _quintic_coefficients(duration_s, p0, v0, a0, p1, v1, a1, cubic=order == 3)
    powers = np.array([t ** k for k in range(6)])
    d_powers = np.array([k * t ** (k - 1) if k > 0 else 0.0 for k in range(6)])
    dd_powers = np.array([k * (k - 1) * t ** (k - 2) if k > 1 else 0.0 for k in range(6)])
    return JointState(coeffs @ powers, coeffs @ d_powers, coeffs @ dd_powers)


def _quintic_coefficients(T: float, p0: FloatArray, v0: FloatArray, a0: FloatArray,
                          p1: FloatArray, v1: FloatArray, a1: FloatArray,
                          cubic: bool) -> FloatArray:
    """Per-joint polynomial coefficients c[j, k] of t**k (k = 0..5)."""
    n = p0.shape[0]
    c = np.zeros((n, 6))
    c[:, 0] = p0
    c[:, 1] = v0
    if cubic:
        c[:, 2] = (3.0 * (p1 - p0) - (2.0 * v0 + v1) * T) / T ** 2
        c[:, 3] = (2.0 * (p0 - p1) + (v0 + v1) * T) / T ** 3
        return c
    c[:, 2] = a0 / 2.0
    c[:, 3] = (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T ** 2) / (
        2.0 * T ** 3)
    c[:, 4] = (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T ** 2) / (
        2.0 * T ** 4)
    c[:, 5] = (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * T - (a0 - a1) * T ** 2) / (2.0 * T ** 5)
    return c
