"""The plan executing and the one queued behind it: when the next begins, or is void.

A sorting controller pipelines: it has the next plan (starting at the running one's end) before
the running one ends. Sent only after the running one's result, the next plan's goal would need
the result's way back and its own way there between the two plans, on the timeline, where the
tool stands still. So the executor takes one goal while a plan runs and queues it; this class
decides, after every event, what becomes of it (the adapters carry that out):

* it **begins** once every segment of the running plan is with the controller
  (:attr:`~raapwaste_executor.machine.PlanExecution.ready_for_successor`), checked against the
  running plan's last point, and the running plan is handed over; or once the running plan
  SUCCEEDED (a last segment without a stamp: its end is known only then), checked against the
  measured state;
* it is **void** when the plan before it ends any other way: it starts where that one should
  have ended. Begun, it is stopped with it: CANCELLED, or PROTECTIVELY_STOPPED when a protective
  stop ended the plan before it (no one cancelled it).

Plain Python; the items are the adapters' own records, ``machine`` gives each one's execution,
and :meth:`PlanQueue.advance` carries the decisions out through the adapter's ``run``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from raapwaste_executor.machine import Command, Phase, PlanExecution
from raapwaste_executor.records import JointStateSample, Outcome

T = TypeVar('T')


@dataclass(frozen=True)
class Begin(Generic[T]):
    """Begin ``item``'s execution behind ``before`` (handed over to it, ``item`` starting from
    its last point), or from the measured state when ``before`` is None."""

    item: T
    before: PlanExecution | None = None


@dataclass(frozen=True)
class Void(Generic[T]):
    """End ``item``'s execution (begun or not) for ``reason``: CANCELLED, or PROTECTIVELY_STOPPED
    when a protective stop ended the plan before it (``stopped``)."""

    item: T
    reason: str
    stopped: bool = False


class PlanQueue(Generic[T]):
    """At most one plan running and ``depth`` (0 or 1) queued behind it.

    An item has begun once its execution left ``Phase.NEW``.

    Args:
        machine: The execution of an item.
        depth: How many goals may wait behind the running one (0: one goal at a time).
    """

    def __init__(self, machine: Callable[[T], PlanExecution], depth: int = 1) -> None:
        if depth not in (0, 1):
            raise ValueError(f'queue depth must be 0 or 1, got {depth}')
        self._machine = machine
        self.depth = depth
        self.items: list[T] = []
        """The running item first, then the queued one; an item leaves with :meth:`retire`
        (or when it has ended and a new one is offered)."""
        self._advancing = False

    def offer(self, item: T) -> bool:
        """A new goal: taken (it runs first, or waits behind the running one) or refused.
        Ended items leave first (their successors were dealt with when they ended; a goal
        ended outside :meth:`advance`, at shutdown, leaves here)."""
        for old in list(self.items):
            if self._done(old):
                self.retire(old)
        if len(self.items) > self.depth:
            return False
        # Goals that arrived together (none begun) run in the order of their start times.
        at = len(self.items)
        while at > 0 and not self.begun(self.items[at - 1]) and \
                self._start_s(self.items[at - 1]) > self._start_s(item):
            at -= 1
        self.items.insert(at, item)
        return True

    def room(self) -> int:
        """How many more goals :meth:`offer` would take now."""
        waiting = [i for i in self.items if not self._done(i)]
        return max(0, self.depth + 1 - len(waiting))

    def _start_s(self, item: T) -> float:
        return self._machine(item).plan.start_time_s

    def _done(self, item: T) -> bool:
        return self._machine(item).done

    def begun(self, item: T) -> bool:
        return self._machine(item).phase is not Phase.NEW

    def active(self) -> list[T]:
        """The begun items whose execution has not ended, in order: events go to these."""
        return [item for item in self.items
                if self._machine(item).phase not in (Phase.NEW, Phase.DONE)]

    def step(self) -> Begin[T] | Void[T] | None:
        """What to do now, if anything: call after every event, and again until None."""
        if not self.items:
            return None
        first = self.items[0]
        if not self.begun(first):
            return Begin(first)
        if len(self.items) < 2:
            return None
        before, queued = self._machine(first), self.items[1]
        if before.done and before.outcome is not Outcome.SUCCEEDED:
            if self._done(queued):
                return None
            ended = before.outcome.name if before.outcome is not None else 'without an outcome'
            return Void(queued, f'the plan before it ended {ended}',
                        before.outcome is Outcome.PROTECTIVELY_STOPPED)
        if self.begun(queued):
            return None
        if before.done:
            return Begin(queued)
        if before.ready_for_successor:
            return Begin(queued, before)
        return None

    def advance(self, now_s: float, measured: JointStateSample | None,
                run: Callable[[T, list[Command]], None], refuse_reason: str = '') -> None:
        """Carry out :meth:`step` until it has nothing more: begin an item (handing the plan
        before it over, or from ``measured`` when nothing runs before it) or void it; ``run``
        carries out an item's commands. With ``refuse_reason`` (a latched protective stop) an
        item's turn refuses it instead. Ended items then leave. Re-entrant calls (from ``run``)
        return at once: the loop here looks again."""
        if self._advancing:
            return
        self._advancing = True
        try:
            while (step := self.step()) is not None:
                execution = self._machine(step.item)
                if isinstance(step, Begin) and refuse_reason:
                    run(step.item, execution.protective_stop(refuse_reason))
                elif isinstance(step, Begin) and step.before is not None:
                    step.before.hand_over()
                    run(step.item, execution.begin(now_s, step.before.final_state(),
                                                   after_predecessor=True))
                elif isinstance(step, Begin):
                    run(step.item, execution.begin(now_s, measured))
                elif step.stopped:
                    # voided by a protective stop: no one cancelled it, the stop ended it
                    run(step.item, execution.protective_stop(step.reason))
                else:
                    run(step.item, execution.cancel(step.reason))
            for item in list(self.items):
                if self._done(item):
                    self.retire(item)
        finally:
            self._advancing = False

    def retire(self, item: T) -> None:
        """``item``'s goal has ended (its result sent): it leaves the queue."""
        self.items = [i for i in self.items if i is not item]
