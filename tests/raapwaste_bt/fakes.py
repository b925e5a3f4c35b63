"""Fake ports for the sorting tree: a scripted cell on a fake clock, logging every call."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from raapwaste_bt.behaviours import NO_MOTION_OUTCOMES  # answered at once, before a motion
from raapwaste_bt.ports import ExecutionReport, GripperStatus, PlanReply, PlanTicket, Ports
from raapwaste_executor.records import JointStateSample, Outcome

T = TypeVar('T')
HOME = JointStateSample(('j1', 'j2'), (0.0, 0.0))
PLAN_DURATION_S = 2.0
"""Each fake plan: tracking for the first quarter, then retreat and the place."""


class FakeClock:
    def __init__(self, now_s: float = 100.0) -> None:
        self.t_s = now_s

    def now_s(self) -> float:
        return self.t_s


@dataclass
class FakePending(Generic[T]):
    value: T
    ready: bool = True
    clock: FakeClock | None = None
    ready_at_s: float = 0.0
    """With a clock: done from this time on."""

    def done(self) -> bool:
        return self.ready and (self.clock is None or self.clock.now_s() >= self.ready_at_s)

    def result(self) -> T:
        return self.value


@dataclass
class FakeExecution:
    cell: FakeCell
    plan: PlanTicket
    home: bool = False
    cancelled: bool = False

    def _t(self) -> float:
        return self.cell.clock.now_s() - self.plan.start_time_s

    def done(self) -> bool:
        if self.cancelled or self.cell.outcome_of(self.plan) in NO_MOTION_OUTCOMES:
            return True
        return self._t() >= self.plan.end_time_s - self.plan.start_time_s

    def result(self) -> ExecutionReport:
        if self.cancelled:
            return ExecutionReport(Outcome.CANCELLED, 'cancelled')
        outcome = self.cell.outcome_of(self.plan)
        if outcome is Outcome.SUCCEEDED:
            self.cell.done_object(self.plan.object_id)
        return ExecutionReport(outcome)

    def segment(self) -> str:
        t_s = self._t()
        if t_s < 0.0:
            return 'waiting'
        if self.home:
            return 'home'
        return 'tracking' if t_s < PLAN_DURATION_S / 4 else 'retreat'

    def cancel(self) -> None:
        if not self.done():
            self.cancelled = True
            self.cell.log.append('cancel')


@dataclass
class FakeCell:
    """Objects 1, 2, 3... in the queue; ``unreachable`` ones are always missed."""

    clock: FakeClock = field(default_factory=FakeClock)
    unreachable: set[int] = field(default_factory=set)
    outcomes: dict[int, Outcome] = field(default_factory=dict)
    queue: list[int] = field(default_factory=lambda: [1, 2, 3, 4])
    log: list[str] = field(default_factory=list)
    requests: list[tuple[JointStateSample, float, tuple[int, ...]]] = field(default_factory=list)
    executions: list[FakeExecution] = field(default_factory=list)
    released: int = 0
    prefetch_delay_s: float = 0.0
    """How long the scheduler takes to answer a prefetch (a request from a plan's end)."""
    prefetch_empty_until_s: float = 0.0
    """Before this time a prefetch finds no plan."""
    stop_reason: str | None = None
    """The protective stop's reason while it is latched."""
    pick_before: list[tuple[tuple[int, float], ...]] = field(default_factory=list)
    """Each request's ``pick_before``."""
    claiming: bool = True
    """Claim as the scheduler does: an object planned once is never offered again, unless a
    request releases it."""
    claimed: set[int] = field(default_factory=set)
    releases: list[tuple[int, ...]] = field(default_factory=list)
    """Each request's ``release_object_ids``."""

    def ports(self) -> Ports:
        return Ports(self.clock, self, self, self, self, self)  # type: ignore[arg-type]

    # SafetyState
    def protective_stop(self) -> str | None:
        return self.stop_reason

    # PlanRequester
    def request(self, start_state: JointStateSample, start_time_s: float,
                exclude_object_ids: tuple[int, ...],
                pick_before: tuple[tuple[int, float], ...] = (),
                release_object_ids: tuple[int, ...] = ()) -> FakePending[PlanReply]:
        self.requests.append((start_state, start_time_s, exclude_object_ids))
        self.pick_before.append(pick_before)
        self.releases.append(release_object_ids)
        self.claimed -= set(release_object_ids)
        before = dict(pick_before)
        kind = 'request' if start_state == HOME else 'prefetch'  # prefetch: from a plan's end
        self.log.append(f'{kind} exclude={list(exclude_object_ids)}')
        delay_s = self.prefetch_delay_s if kind == 'prefetch' else 0.0
        if kind == 'prefetch' and self.clock.now_s() < self.prefetch_empty_until_s:
            return FakePending(PlanReply(None, 'nothing in reach yet'))
        for object_id in self.queue:
            # the plan grasps at its start (a ticket without a grasp time is claimed so)
            if object_id not in exclude_object_ids and object_id not in self.claimed \
                    and start_time_s < before.get(object_id, math.inf):
                if self.claiming:
                    self.claimed.add(object_id)
                end = JointStateSample(('j1', 'j2'), (0.1 * object_id, 0.0))
                return FakePending(PlanReply(PlanTicket(
                    object_id, start_time_s, start_time_s + PLAN_DURATION_S, end)),
                    clock=self.clock, ready_at_s=self.clock.now_s() + delay_s)
        return FakePending(PlanReply(None, 'queue empty'))

    # PlanExecutor
    def execute(self, plan: PlanTicket) -> FakeExecution:
        self.log.append(f'execute {plan.object_id}')
        execution = FakeExecution(self, plan)
        self.executions.append(execution)
        return execution

    def go_home(self, start_state: JointStateSample) -> FakeExecution:
        self.log.append('home')
        now_s = self.clock.now_s()
        return FakeExecution(self, PlanTicket(0, now_s + 0.1, now_s + 0.6, HOME), home=True)

    def outcome_of(self, plan: PlanTicket) -> Outcome:
        return self.outcomes.get(plan.object_id, Outcome.SUCCEEDED)

    def done_object(self, object_id: int) -> None:
        if object_id in self.queue:
            self.queue.remove(object_id)

    # Gripper
    def status(self) -> GripperStatus:
        for execution in self.executions:
            if not execution.done() and execution.segment() == 'retreat' and \
                    execution.plan.object_id not in self.unreachable:
                return GripperStatus(True, execution.plan.object_id, self.clock.now_s())
        return GripperStatus(False, stamp_s=self.clock.now_s())

    def release(self) -> FakePending[bool]:
        self.released += 1
        self.log.append('release')
        return FakePending(True)

    # RobotState
    def joint_state(self) -> JointStateSample:
        return HOME


def run(root: Any, cell: FakeCell, seconds: float, dt_s: float = 0.05,
        until: Any = None) -> None:
    """Tick ``root`` every ``dt_s`` of fake time for ``seconds`` (or until ``until()``)."""
    steps = int(round(seconds / dt_s))
    for _ in range(steps):
        root.tick_once()
        if until is not None and until():
            return
        cell.clock.t_s += dt_s
