"""Plain value types of the executor: outcomes and gripper replies.

The plan it runs is the one plan record, :mod:`raapwaste_robots.plans`, and the joint state
the one :class:`~raapwaste_robots.model.JointStateSample`. No ROS types here:
``raapwaste_executor.conversions`` turns messages into these records.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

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


@dataclass(frozen=True)
class GripperReply:
    """What the gripper said to a command, and whether it holds an object afterwards
    (``queued``: the command waits for its time, so ``object_held`` is from before it)."""

    success: bool
    object_held: bool = False
    message: str = ''
    queued: bool = False
