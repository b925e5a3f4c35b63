"""Small plans for executor tests."""

from __future__ import annotations

from raapwaste_executor.records import JointStateSample
from raapwaste_robots.plans import (
    GripperAction,
    GripperCommand,
    Plan,
    Segment,
    Trajectory,
    TrajectoryPoint,
)

JOINTS = ('j1', 'j2')
GRASP = GripperCommand(GripperAction.GRASP, pressure_pa=-60000.0)
RELEASE = GripperCommand(GripperAction.RELEASE)


def segment(name: str, t_offset_s: float, q0: float, q1: float, duration_s: float = 1.0,
            command: GripperCommand | None = None) -> Segment:
    """A two-point segment moving both joints from q0 to q1 in ``duration_s``."""
    trajectory = Trajectory(JOINTS, (TrajectoryPoint(0.0, (q0, q0), (0.0, 0.0)),
                                     TrajectoryPoint(duration_s, (q1, q1), (0.0, 0.0))))
    return Segment(name, t_offset_s, trajectory, command or GripperCommand())


def two_segment_plan(start_time_s: float = 10.0) -> Plan:
    """approach 0 → 0.5 rad in 1 s, grasp, retreat 0.5 → 0.2 rad in 1 s at t_offset 1 s."""
    return Plan(7, start_time_s, (segment('approach', 0.0, 0.0, 0.5, command=GRASP),
                                  segment('retreat', 1.0, 0.5, 0.2)))


def state(q: float, stamp_s: float = 0.0, names: tuple[str, ...] = JOINTS) -> JointStateSample:
    return JointStateSample(names, tuple(q for _ in names), tuple(0.0 for _ in names), stamp_s)
