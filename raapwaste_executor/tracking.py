"""Tracking error: the measured joint state against a segment's desired trajectory.

The desired positions are the trajectory's points linearly interpolated in time. Because the
moment the controller started the segment is only known to within message latency, the error
is the smallest over a window of ``time_slack_s`` either side of the nominal time: a robot a
few milliseconds behind is not disturbed, a robot pushed off its path is.

Also the graph's timing the node watches: the real-time factor and request round trips.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from raapwaste_executor.records import JointStateSample
from raapwaste_robots.plans import Trajectory

_WINDOW_STEP_S = 0.01  # the window is sampled every 10 ms (11 samples over +-50 ms)


def desired_positions(trajectory: Trajectory, t_s: float | np.ndarray) -> np.ndarray:
    """Positions at ``t_s`` after the trajectory's start, held at the ends.

    ``t_s`` may be an array of times: the result is then (times, joints).
    """
    times, positions = trajectory.arrays
    columns = [np.interp(t_s, times, positions[:, j]) for j in range(positions.shape[1])]
    return np.stack(columns, axis=-1)


def tracking_error_rad(trajectory: Trajectory, t_s: float, state: JointStateSample,
                       time_slack_s: float = 0.0) -> float:
    """Max |measured − desired| over the joints, minimised over the time window.

    Returns inf when the state lacks one of the trajectory's joints.
    """
    measured_by_name = state.position_of()
    if any(name not in measured_by_name for name in trajectory.joint_names):
        return math.inf
    measured = np.array([measured_by_name[name] for name in trajectory.joint_names])
    samples = 2 * max(1, math.ceil(time_slack_s / _WINDOW_STEP_S)) + 1
    offsets = np.linspace(-time_slack_s, time_slack_s, samples) if time_slack_s > 0 \
        else np.zeros(1)
    desired = desired_positions(trajectory, t_s + offsets)  # (offsets, joints)
    return float(np.min(np.max(np.abs(desired - measured), axis=1)))


def is_standstill(state: JointStateSample, max_speed_rps: float) -> bool | None:
    """True when every joint speed is below ``max_speed_rps``; None without velocities."""
    if not state.velocities:
        return None
    return bool(max(abs(v) for v in state.velocities) <= max_speed_rps)


class RealTimeFactor:
    """Sim time per wall time, measured over windows of about ``window_s`` wall seconds.

    The executor's latency allowance is wall time (DDS round trips) and its checks are in sim
    time: the factor converts one into the other.
    """

    def __init__(self, window_s: float = 1.0) -> None:
        self._window_s = window_s
        self._since: tuple[float, float] | None = None
        self.factor = 1.0

    def update(self, sim_s: float, wall_s: float) -> float:
        if self._since is None or sim_s < self._since[0]:
            self._since = (sim_s, wall_s)
        elif wall_s - self._since[1] >= self._window_s:
            self.factor = (sim_s - self._since[0]) / (wall_s - self._since[1])
            self._since = (sim_s, wall_s)
        return self.factor


class RoundTrips:
    """The latest round trips of a request (sim s), for /diagnostics.

    The executor sends each segment ``segment_send_lead_s`` before its stamp; the goal's round
    trip (send to acceptance, an upper bound on its latency) says whether that lead suffices.
    """

    def __init__(self, keep: int = 500) -> None:
        self._samples: deque[float] = deque(maxlen=keep)
        self.count = 0

    def add(self, round_trip_s: float) -> None:
        self._samples.append(round_trip_s)
        self.count += 1

    def summary(self) -> str:
        """'p50 / p90 / max' in ms over the latest samples ('' before any)."""
        if not self._samples:
            return ''
        p50, p90, top = np.percentile(np.array(self._samples), [50.0, 90.0, 100.0])
        return f'{1e3 * p50:.0f} / {1e3 * p90:.0f} / {1e3 * top:.0f} ms'
