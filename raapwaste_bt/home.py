"""The way home: a jerk-limited, straight joint-space motion (Ruckig) to the robot's home.

It is a recovery move from wherever a failed plan left the robot, planned without collision
checking (the robot is above the belt or bins, and home is above the belt); the scheduler owns
collision-checked planning.
"""

from __future__ import annotations

import numpy as np

from raapwaste_bt.errors import HomeMotionError
from raapwaste_executor.records import JointStateSample
from raapwaste_robots.model import JointLimits
from raapwaste_robots.plans import Trajectory, TrajectoryPoint
from raapwaste_scheduler.trajectory import ruckig_motion


def home_trajectory(start: JointStateSample, joint_names: tuple[str, ...], home_q: np.ndarray,
                    limits: JointLimits, dt_s: float = 0.05) -> Trajectory:
    """Rest-to-rest motion from ``start`` to ``home_q`` (ordered as ``joint_names``).

    Raises:
        HomeMotionError: a joint missing from ``start``, or Ruckig cannot make the motion.
    """
    measured = start.position_of()
    missing = [name for name in joint_names if name not in measured]
    if missing:
        raise HomeMotionError(f'joint state lacks {missing}')
    q0 = np.array([measured[name] for name in joint_names])
    q0 = np.clip(q0, limits.lower, limits.upper)  # a disturbance may push a hair past a limit
    samples = ruckig_motion(q0, np.asarray(home_q, dtype=float), limits, dt_s, straight=True)
    if isinstance(samples, str):
        raise HomeMotionError(f'no motion home: {samples}')
    points = tuple(TrajectoryPoint(float(t), tuple(map(float, q)), tuple(map(float, qd)))
                   for t, q, qd in zip(samples.t_s, samples.q, samples.qd, strict=True))
    if len(points) == 1 or points[-1].time_from_start_s <= 0.0:
        points = (TrajectoryPoint(dt_s, tuple(map(float, home_q)), (0.0,) * len(joint_names)),)
    return Trajectory(joint_names, points)
