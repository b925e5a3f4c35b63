"""The plan record: what the scheduler plans, the tree hands on and the executor runs.

One plan for one object: segments of joint trajectories, each with the gripper command at its
end, and the time the robot must start the first. It is the ``ManipulationPlan`` message's
shape: a segment's trajectory carries its joint names, its absolute start time (the header
stamp; 0 = start on receipt) and points timed from its own start, and a gripper command is the
common one that every gripper takes (the finger uses ``opening_m``, the cup ``pressure_pa``).
The scheduler's :class:`~raapwaste_scheduler.records.ManipulationPlan` is this record with
what the scheduler knows about it; the executor takes either. Times are seconds on the cell's
clock (sim time), angles radians, openings metres, pressures Pa.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np


class GripperAction(IntEnum):
    """What a gripper command does; the values are the GripperCommand message's codes."""

    NONE = 0
    """Leave the gripper as it is."""
    GRASP = 1
    """Close the fingers to the opening / build up suction to the pressure."""
    RELEASE = 2
    """Open the fingers to the opening / vent to ambient."""
    PREPARE = 3
    """Pre-shape: open the fingers before a grasp."""


@dataclass(frozen=True)
class GripperCommand:
    """One command for any gripper: finger uses ``opening_m``, vacuum ``pressure_pa``."""

    action: GripperAction = GripperAction.NONE
    opening_m: float = 0.0
    pressure_pa: float = 0.0
    max_effort_n: float = 0.0


@dataclass(frozen=True)
class TrajectoryPoint:
    """One waypoint; ``time_from_start_s`` counts from the trajectory's own start. Velocities
    and accelerations are optional (empty)."""

    time_from_start_s: float
    positions: tuple[float, ...]
    velocities: tuple[float, ...] = ()
    accelerations: tuple[float, ...] = ()


@dataclass(frozen=True)
class Trajectory:
    """A joint trajectory; ``start_time_s`` is its header stamp (0 = start on receipt)."""

    joint_names: tuple[str, ...]
    points: tuple[TrajectoryPoint, ...]
    start_time_s: float = 0.0

    @property
    def duration_s(self) -> float:
        return self.points[-1].time_from_start_s if self.points else 0.0

    @functools.cached_property
    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (n,), positions (n, joints)), built once: the tracking check samples the
        trajectory at every joint state."""
        return (np.array([p.time_from_start_s for p in self.points], dtype=np.float64),
                np.array([p.positions for p in self.points], dtype=np.float64))


@dataclass(frozen=True)
class Segment:
    """One plan segment; ``t_offset_s`` is its start after the plan's start time."""

    name: str
    t_offset_s: float
    trajectory: Trajectory
    gripper_command_at_end: GripperCommand = field(default_factory=GripperCommand)


@dataclass(frozen=True)
class Plan:
    """A manipulation plan for one object, valid only if started at ``start_time_s``."""

    object_id: int
    start_time_s: float
    segments: tuple[Segment, ...]
    initial_gripper_command: GripperCommand = field(default_factory=GripperCommand)

    @property
    def end_time_s(self) -> float:
        """When the last segment ends (the start time for a plan without points)."""
        if not self.segments or not self.segments[-1].trajectory.points:
            return self.start_time_s
        last = self.segments[-1]
        return self.start_time_s + last.t_offset_s + last.trajectory.duration_s

    @property
    def grasp_time_s(self) -> float:
        """When the grasp is commanded (the end of the first segment that ends with GRASP);
        the start time for a plan without one."""
        for segment in self.segments:
            if segment.gripper_command_at_end.action is GripperAction.GRASP:
                return self.start_time_s + segment.t_offset_s + segment.trajectory.duration_s
        return self.start_time_s

    @property
    def end_positions(self) -> tuple[float, ...]:
        """The last point's positions (empty for a plan without points)."""
        if not self.segments or not self.segments[-1].trajectory.points:
            return ()
        return self.segments[-1].trajectory.points[-1].positions
