"""Tracking error: the measured joint state against a segment's desired trajectory.

The desired positions are the trajectory's points linearly interpolated in time. Because the
moment the controller started the segment is only known to within message latency, the error
is the smallest over a window of ``time_slack_s`` either side of the nominal time: a robot a
few milliseconds behind is not disturbed, a robot pushed off its path is.
"""

from __future__ import annotations

import math

import numpy as np

from raapwaste_executor.records import JointStateSample, Trajectory

_WINDOW_SAMPLES = 11  # 10 ms steps over the default 50 ms slack


def desired_positions(trajectory: Trajectory, t_s: float) -> np.ndarray:
    """Positions at ``t_s`` after the trajectory's start, held at the ends."""
    times = np.array([p.time_from_start_s for p in trajectory.points])
    positions = np.array([p.positions for p in trajectory.points])
    return np.array([np.interp(t_s, times, positions[:, j]) for j in range(positions.shape[1])])


def tracking_error_rad(trajectory: Trajectory, t_s: float, state: JointStateSample,
                       time_slack_s: float = 0.0) -> float:
    """Max |measured − desired| over the joints, minimised over the time window.

    Returns inf when the state lacks one of the trajectory's joints.
    """
    measured_by_name = state.position_of()
    if any(name not in measured_by_name for name in trajectory.joint_names):
        return math.inf
    measured = np.array([measured_by_name[name] for name in trajectory.joint_names])
    offsets = np.linspace(-time_slack_s, time_slack_s, _WINDOW_SAMPLES) if time_slack_s > 0 \
        else np.zeros(1)
    return float(min(np.max(np.abs(measured - desired_positions(trajectory, t_s + dt)))
                     for dt in offsets))


def is_standstill(state: JointStateSample, max_speed_rps: float) -> bool | None:
    """True when every joint speed is below ``max_speed_rps``; None without velocities."""
    if not state.velocities:
        return None
    return bool(max(abs(v) for v in state.velocities) <= max_speed_rps)
