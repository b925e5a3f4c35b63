"""Plain value types of the executor: plans, segments, joint states, gripper commands, outcomes.

No ROS types here: ``raapwaste_executor.conversions`` turns messages into these records. Times
are seconds on the node's clock (sim time), angles radians, openings metres, pressures Pa.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from raapwaste_robots.model import JointStateSample as JointStateSample  # the one record


class Outcome(IntEnum):
    """How an execution ended; the values are ExecutePlan.Result's outcome codes."""

    SUCCEEDED = 0
    """Every segment ran and every gripper command succeeded."""
    LATE = 1
    """The plan's start time had passed when the goal arrived."""
    START_STATE_MISMATCH = 2
    """The first point is farther than the start tolerance from the measured joint state."""
    TIMED_OUT = 3
    """A segment (or gripper command) took longer than allowed."""
    ABORTED_ON_DISTURBANCE = 4
    """The tracking error exceeded the disturbance threshold; the robot was stopped."""
    CONTROLLER_FAILED = 5
    """The controller rejected or aborted a segment."""
    GRIPPER_FAILED = 6
    """The gripper refused a command or did not answer."""
    CANCELLED = 7
    """The client cancelled the goal; the robot was stopped."""
    PROTECTIVELY_STOPPED = 8
    """A protective stop is latched; nothing moves until it is reset."""
    INVALID_PLAN = 9
    """The plan is malformed."""


class GripperAction(IntEnum):
    """GripperCommand.action codes."""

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
class GripperReply:
    """What the gripper said to a command, and whether it holds an object afterwards
    (``queued``: the command waits for its time, so ``object_held`` is from before it)."""

    success: bool
    object_held: bool = False
    message: str = ''
    queued: bool = False


@dataclass(frozen=True)
class TrajectoryPoint:
    """One waypoint; ``time_from_start_s`` counts from the trajectory's own start."""

    time_from_start_s: float
    positions: tuple[float, ...]
    velocities: tuple[float, ...] = ()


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
