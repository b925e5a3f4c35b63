"""A robot of a line claims each piece before it commits a plan for it: the tree's ports,
wrapped.

:class:`LineClaims` sits between the sorting tree and the robot's planner and executor ports,
with the robot's :class:`~raapwaste_line.claims.ClaimBook`:

- a plan request excludes every piece another robot holds with a committed claim, and asks
  for the pieces others hold uncommitted only a grasp before theirs (the claim that beats
  theirs);
- a plan the scheduler returns is claimed (at its grasp time) before the tree sees it; a piece
  someone else took meanwhile comes back as no plan, with the reason, and the next request
  releases it at the scheduler (which would never plan it again otherwise);
- a plan's claim is committed ``commit_lead_s`` before its start (at a poll, an execution or
  news, whichever comes first after that), and announced so;
- a plan runs only while its claim holds; a claim lost to a better one (a race, or an earlier
  pick before the commitment, resolved by the book) cancels the plan before it starts, or
  counts it when it had started;
- a plan that fails or is cancelled releases its claim: the piece is free for the robots
  downstream. A plan that succeeds keeps it until the book lets it go stale: the piece is in a
  bin, and the robots downstream, whose queues still hold it, must leave it. A plan the tree
  never ran is void once its start time has passed (a plan is valid only if started then),
  and so is its claim.

The transport is the caller's: it sends :meth:`LineClaims.announcement` (at every change and
periodically) and hands each peer's announcement to :meth:`LineClaims.hear`. Over a network
(``await_confirmation``) a plan is held back until every live peer has acknowledged its claim
(:meth:`~raapwaste_line.claims.ClaimBook.confirmed`), and void if its start time comes first;
in one process the acknowledgements come before the call returns. Plain Python.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from raapwaste_bt.ports import (
    Clock,
    ExecutionHandle,
    ExecutionReport,
    Pending,
    PickBefore,
    PlanExecutor,
    PlanReply,
    PlanRequester,
    PlanTicket,
)
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_line.claims import Announcement, ClaimBook, ClaimRefusal


@dataclass
class ClaimingStats:
    """What the claiming did to this robot's plans."""

    plans_refused: int = 0
    """Plans dropped because another robot held the piece by the time they came."""
    cancelled_before_start: int = 0
    """Plans cancelled before their start because their claim was lost."""
    lost_after_start: int = 0
    """Claims lost while their plan already ran (should stay 0: see ``confirmed``)."""
    unconfirmed_at_start: int = 0
    """Plans sent before every live peer acknowledged their claim (or, when awaiting
    confirmation, void because their start came first)."""
    taken: int = 0
    """Plans that succeeded: their claims stay until they go stale."""


class _Refused:
    """An execution refused before it reached the executor."""

    def __init__(self, message: str) -> None:
        self._report = ExecutionReport(Outcome.CANCELLED, message)

    def done(self) -> bool:
        return True

    def result(self) -> ExecutionReport:
        return self._report

    def segment(self) -> str:
        return ''

    def cancel(self) -> None:
        return None


class _AwaitingConfirmation:
    """A plan held back until its claim is confirmed, then handed to the executor; void (a
    cancellation) when its start time comes first, or when the claim is lost or the tree
    cancels it meanwhile."""

    def __init__(self, claims: LineClaims, plan: PlanTicket) -> None:
        self._claims = claims
        self._plan = plan
        self._inner: ExecutionHandle | None = None
        self._report: ExecutionReport | None = None

    def advance(self) -> None:
        """Send the plan once confirmed, or void it (called at every look and every news)."""
        if self._inner is not None or self._report is not None:
            return
        claims, plan = self._claims, self._plan
        now_s = claims.clock.now_s()
        if not claims.book.holds(plan.object_id):
            self._void(f'object {plan.object_id}: the claim was lost to another robot')
        elif claims.book.confirmed(plan.object_id, now_s):
            self._inner = claims.executor.execute(plan)
            if claims._commit_due(now_s):  # confirmed late, its start near already
                claims._changed()
        elif now_s >= plan.start_time_s:
            claims.stats.unconfirmed_at_start += 1
            self._void(f'object {plan.object_id}: its claim was not confirmed by every robot '
                       'before the plan\'s start')

    def _void(self, message: str) -> None:
        self._report = ExecutionReport(Outcome.CANCELLED, message)

    def done(self) -> bool:
        self.advance()
        return self._report is not None or (self._inner is not None and self._inner.done())

    def result(self) -> ExecutionReport:
        if self._inner is not None:
            return self._inner.result()
        return self._report or ExecutionReport(Outcome.CANCELLED, 'not done')

    def segment(self) -> str:
        return self._inner.segment() if self._inner is not None else ''

    def cancel(self) -> None:
        if self._inner is not None:
            self._inner.cancel()
        elif self._report is None:
            self._void(f'object {self._plan.object_id}: cancelled before its claim was '
                       'confirmed')


class _ClaimedReply:
    """The scheduler's reply, with its plan claimed (or dropped) when first read."""

    def __init__(self, pending: Pending[PlanReply], claims: LineClaims) -> None:
        self._pending, self._claims = pending, claims
        self._reply: PlanReply | None = None

    def done(self) -> bool:
        return self._reply is not None or self._pending.done()

    def result(self) -> PlanReply:
        if self._reply is None:
            self._reply = self._claims._claim(self._pending.result())
        return self._reply


class LineClaims:
    """One robot's claiming, as a planner and an executor port of its tree.

    Args:
        book: The robot's claim book.
        clock: The robot's clock (the line's one clock).
        planner: The robot's planner port.
        executor: The robot's executor port.
        on_change: Told when the book changed (a claim made or released): send an
            announcement now.
        await_confirmation: Hold each plan back until its claim is confirmed (a line over a
            network, where acknowledgements take time).
        commit_lead_s: A plan's claim is committed this long before its start, s (≥ 0).
    """

    def __init__(self, book: ClaimBook, clock: Clock, planner: PlanRequester,
                 executor: PlanExecutor, on_change: Callable[[], None] | None = None,
                 await_confirmation: bool = False, commit_lead_s: float = 0.3) -> None:
        if not (math.isfinite(commit_lead_s) and commit_lead_s >= 0.0):
            raise ValueError(f'commit_lead_s {commit_lead_s}: must be a finite number ≥ 0')
        self.commit_lead_s = commit_lead_s
        self.book = book
        self.await_confirmation = await_confirmation
        self.clock = clock
        self.planner = planner
        self.executor = executor
        self.on_change = on_change
        self.stats = ClaimingStats()
        self._running: dict[int, tuple[PlanTicket, ExecutionHandle]] = {}
        self._offered: dict[int, PlanTicket] = {}  # claimed, handed to the tree, not yet run
        self._refused: list[int] = []  # plans refused: their objects, to release

    # -- PlanRequester ---------------------------------------------------------------------------

    def request(self, start_state: JointStateSample, start_time_s: float,
                exclude_object_ids: tuple[int, ...], pick_before: PickBefore = (),
                release_object_ids: tuple[int, ...] = ()) -> _ClaimedReply:
        self.poll()
        now_s = self.clock.now_s()
        exclude = set(exclude_object_ids) | self.book.committed_by_others(now_s)
        before = dict(pick_before)
        for object_id, t_s in self.book.pick_before(now_s).items():
            if object_id not in exclude:
                before[object_id] = min(t_s, before.get(object_id, math.inf))
        release = tuple(dict.fromkeys((*release_object_ids, *self._refused)))
        self._refused.clear()
        return _ClaimedReply(self.planner.request(
            start_state, start_time_s, tuple(sorted(exclude)), tuple(sorted(before.items())),
            release), self)

    def _claim(self, reply: PlanReply) -> PlanReply:
        ticket = reply.plan
        if ticket is None or ticket.object_id <= 0:
            return reply
        pick_t_s = ticket.grasp_time_s if math.isfinite(ticket.grasp_time_s) \
            else ticket.start_time_s
        outcome = self.book.claim(ticket.object_id, pick_t_s, self.clock.now_s())
        if isinstance(outcome, ClaimRefusal):
            self.stats.plans_refused += 1
            self._refused.append(ticket.object_id)
            return PlanReply(None, f'object {ticket.object_id}: {outcome.value}')
        self._offered[ticket.object_id] = ticket
        self._changed()
        return reply

    # -- PlanExecutor ----------------------------------------------------------------------------

    def execute(self, plan: PlanTicket) -> ExecutionHandle:
        self.poll()
        if plan.object_id > 0 and not self.book.holds(plan.object_id):
            self.stats.cancelled_before_start += 1
            return _Refused(f'object {plan.object_id}: the claim was lost to another robot')
        handle: ExecutionHandle
        if plan.object_id > 0 and not self.book.confirmed(plan.object_id, self.clock.now_s()):
            if self.await_confirmation:
                handle = _AwaitingConfirmation(self, plan)
            else:
                self.stats.unconfirmed_at_start += 1
                handle = self.executor.execute(plan)
        else:
            handle = self.executor.execute(plan)
        if plan.object_id > 0:
            self._offered.pop(plan.object_id, None)
            self._running[plan.object_id] = (plan, handle)
            if self._commit_due(self.clock.now_s()):  # its start is near already
                self._changed()
        return handle

    def go_home(self, start_state: JointStateSample) -> ExecutionHandle:
        return self.executor.go_home(start_state)

    # -- the line --------------------------------------------------------------------------------

    def announcement(self) -> Announcement:
        """This robot's announcement to send now."""
        return self.book.announcement(self.clock.now_s())

    def hear(self, announcement: Announcement) -> bool:
        """Take a peer's announcement; cancel the plans whose claim it took. True when an
        early announcement is due (the peer waits for an acknowledgement, or a claim was
        committed)."""
        now_s = self.clock.now_s()
        committed = self._commit_due(now_s)  # a claim due to stand stands against this news
        outcome = self.book.hear(announcement, now_s)
        for object_id in outcome.lost:
            self._offered.pop(object_id, None)
            running = self._running.pop(object_id, None)
            if running is None:
                continue
            ticket, handle = running
            if now_s < ticket.start_time_s:
                self.stats.cancelled_before_start += 1
            else:
                self.stats.lost_after_start += 1
            handle.cancel()
        for _, handle in self._running.values():
            if isinstance(handle, _AwaitingConfirmation):
                handle.advance()  # the news may be the acknowledgement it waits for
        return outcome.acknowledge or committed

    def poll(self) -> None:
        """Release the claims of the plans that ended, and of those never run by their start
        time; let silent peers' claims lapse."""
        now_s = self.clock.now_s()
        freed = []
        for object_id in [o for o, (_, handle) in self._running.items() if handle.done()]:
            _, handle = self._running.pop(object_id)
            if handle.result().outcome is Outcome.SUCCEEDED:
                self.stats.taken += 1  # the claim stays until it goes stale
            else:
                freed.append(object_id)
        for object_id in [o for o, t in self._offered.items() if now_s > t.start_time_s]:
            del self._offered[object_id]
            if object_id not in self._running:  # a second plan for a piece its first runs for
                freed.append(object_id)
        released = [o for o in freed if self.book.release(o)]
        self.book.expire(now_s)
        if self._commit_due(now_s) or released:
            self._changed()

    def _commit_due(self, now_s: float) -> bool:
        """Commit the claims of the running plans that start within ``commit_lead_s`` (when
        awaiting confirmation, once confirmed: until then the plan may still be void); True
        when one was."""
        due = [o for o, (ticket, _) in self._running.items()
               if now_s >= ticket.start_time_s - self.commit_lead_s
               and (not self.await_confirmation or self.book.confirmed(o, now_s))]
        return any([self.book.commit(o) for o in due])

    def _changed(self) -> None:
        if self.on_change is not None:
            self.on_change()
