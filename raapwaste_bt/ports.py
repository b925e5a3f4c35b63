"""What the sorting tree talks to: plain-Python ports, injected into :func:`create_root`.

The behaviours never see ROS. The node (``raapwaste_bt.node``) implements these ports over the
GetPlan service, the ExecutePlan action and the gripper; tests implement them with fakes.
Every call starts work and returns at once; the tree polls the returned handle on later ticks
(start → poll → result, as nav2_simple_commander's tasks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, TypeVar

from raapwaste_executor.records import JointStateSample, Outcome

T_co = TypeVar('T_co', covariant=True)


class Pending(Protocol[T_co]):
    """A call in flight."""

    def done(self) -> bool:
        """True once :meth:`result` is available."""
        ...

    def result(self) -> T_co:
        """The answer; only valid once :meth:`done`."""
        ...


@dataclass(frozen=True)
class PlanTicket:
    """A plan as the tree sees it: what it is for, when it starts and ends, where it ends.

    ``payload`` is the plan itself for the executor port (opaque to the tree).
    """

    object_id: int
    start_time_s: float
    end_time_s: float
    end_state: JointStateSample
    payload: Any = None
    grasp_time_s: float = math.nan
    """When the plan grasps its piece (nan: unknown; a claim then takes the start time)."""


@dataclass(frozen=True)
class PlanReply:
    """The scheduler's answer: a plan, or the reason there is none."""

    plan: PlanTicket | None
    reason: str = ''


@dataclass(frozen=True)
class ExecutionReport:
    """How an execution ended (the executor's result)."""

    outcome: Outcome
    message: str = ''
    segments_completed: int = 0
    object_held: bool = False


@dataclass(frozen=True)
class GripperStatus:
    """The gripper's latest state (from ``/gripper/state``)."""

    object_held: bool
    held_object_id: int = 0
    stamp_s: float = 0.0


class ExecutionHandle(Protocol):
    """An execution in flight."""

    def done(self) -> bool: ...

    def result(self) -> ExecutionReport: ...

    def segment(self) -> str:
        """Name of the segment executing now ('waiting' before the start, '' unknown)."""
        ...

    def cancel(self) -> None: ...


class Clock(Protocol):
    """The node's clock (sim time)."""

    def now_s(self) -> float: ...


PickBefore = tuple[tuple[int, float], ...]
"""(object id, time s): plan for the object only with a grasp strictly before that time."""


class PlanRequester(Protocol):
    """Asks the scheduler for a plan starting at ``start_state`` at ``start_time_s``, for no
    object of ``exclude_object_ids`` and for those of ``pick_before`` only with a grasp before
    their time (a piece another robot of a line would pick then), after the scheduler has
    queued the objects of ``release_object_ids`` again (plans dropped without sorting their
    object: the scheduler claims each object it plans for, and forgets it otherwise)."""

    def request(self, start_state: JointStateSample, start_time_s: float,
                exclude_object_ids: tuple[int, ...], pick_before: PickBefore = (),
                release_object_ids: tuple[int, ...] = ()) -> Pending[PlanReply]: ...


class PlanExecutor(Protocol):
    """Runs plans on the executor, and moves the robot home."""

    def execute(self, plan: PlanTicket) -> ExecutionHandle: ...

    def go_home(self, start_state: JointStateSample) -> ExecutionHandle: ...


class Gripper(Protocol):
    """The gripper as the tree needs it: its state, and letting go."""

    def status(self) -> GripperStatus | None: ...

    def release(self) -> Pending[bool]: ...


class RobotState(Protocol):
    """The latest measured joint state."""

    def joint_state(self) -> JointStateSample | None: ...


class SafetyState(Protocol):
    """The executor's protective stop, as far as it is known."""

    def protective_stop(self) -> str | None:
        """The latched stop's reason, or None when no stop is latched."""
        ...


BLACKBOARD_NAMESPACE = '/sorting'
"""Where a tree keeps its keys on py_trees' blackboard, which is one per process."""


@dataclass(frozen=True)
class Ports:
    """Everything the tree is connected to, and where its keys live on the blackboard (one
    namespace per tree, when several trees share a process: the robots of a headless line)."""

    clock: Clock
    planner: PlanRequester
    executor: PlanExecutor
    gripper: Gripper
    robot: RobotState
    safety: SafetyState
    blackboard: str = BLACKBOARD_NAMESPACE
