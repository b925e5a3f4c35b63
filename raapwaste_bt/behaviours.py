"""The sorting tree's behaviours. Each update returns at once; slow work goes through ports.

Data first: the ``*ToBlackboard`` behaviours copy the ports' latest data onto the blackboard
(namespace ``/sorting``) every tick; the deciding behaviours read that snapshot and register the
keys they read and write.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Access, Status

from raapwaste_bt.config import SortingConfig
from raapwaste_bt.ports import (
    BLACKBOARD_NAMESPACE,
    ExecutionHandle,
    Pending,
    PlanReply,
    PlanTicket,
    Ports,
)
from raapwaste_executor.records import Outcome

NAMESPACE = BLACKBOARD_NAMESPACE
NO_MOTION_OUTCOMES = frozenset({Outcome.LATE, Outcome.START_STATE_MISMATCH,
                                Outcome.INVALID_PLAN})
"""Outcomes refused before the robot moved: nothing to undo but the plan."""
AFTER_GRASP_SEGMENTS = frozenset({'retreat', 'pre_place', 'place_approach', 'place_retreat'})
"""Segments that run once the tracking segment (and its grasp) are over."""


def blackboard_defaults() -> dict[str, Any]:
    """Every key of the tree and its value at the start."""
    return {
        'now_s': 0.0, 'joint_state': None, 'gripper': None,
        'plan': None, 'plan_serial': 0, 'execution': None, 'plan_execution': None,
        'report': None, 'failure': '', 'grasp_held_for': -1,
        'last_succeeded': -1, 'next_plan': None, 'next_for': -1, 'next_request': None,
        'next_execution': None, 'to_release': (), 'orphans': (),
        'handover_lag_s': 0.0,
        'attempts': {}, 'excluded': (), 'stats': {'sorted': 0, 'failed': 0, 'skipped': 0,
                                                  'placed_unverified': 0,
                                                  'missed_grasps': 0, 'pipelined': 0,
                                                  'waits_at_home': 0, 'protective_stops': 0,
                                                  'retried': 0},
    }


class _Behaviour(py_trees.behaviour.Behaviour):
    """A behaviour with a blackboard client on the tree's namespace."""

    def __init__(self, name: str, ports: Ports, config: SortingConfig,
                 reads: tuple[str, ...] = (), writes: tuple[str, ...] = ()) -> None:
        super().__init__(name)
        self.ports = ports
        self.config = config
        self.bb = self.attach_blackboard_client(name=name, namespace=ports.blackboard)
        for key in reads:
            self.bb.register_key(key=key, access=Access.READ)
        for key in writes:
            self.bb.register_key(key=key, access=Access.WRITE)


def drop_queued(bb: Any) -> None:
    """Cancel the pipelined plan's execution queued at the executor, if any."""
    queued: ExecutionHandle | None = bb.next_execution
    bb.next_execution = None
    if queued is not None and not queued.done():
        queued.cancel()


# The scheduler claims the object of every plan it hands out and never plans it again, unless
# released: each plan the tree drops without sorting its object is released with the next
# request (``to_release``), and so is the plan of an answer the tree stopped waiting for
# (``orphans``), once it comes.

def abandon(bb: Any, plan: PlanTicket | None) -> None:
    """The tree drops ``plan`` without sorting its object: the next request releases it."""
    if plan is not None and plan.object_id > 0:  # take_releases sends each once
        bb.to_release = (*bb.to_release, plan.object_id)


def drop_pipelined(bb: Any) -> None:
    """Drop the pipelined plan (released), its execution queued at the executor, and the
    request out for one (its answer released when it comes)."""
    drop_queued(bb)
    abandon(bb, bb.next_plan)
    if bb.next_request is not None:
        bb.orphans = (*bb.orphans, bb.next_request[1])
    bb.next_plan, bb.next_for, bb.next_request = None, -1, None


def take_releases(bb: Any) -> tuple[int, ...]:
    """The objects the request about to go releases: those of the dropped plans, and of the
    plans in the answers of orphaned requests that have come; forgotten once taken."""
    ids, waiting = list(bb.to_release), []
    for pending in bb.orphans:
        if not pending.done():
            waiting.append(pending)
        elif (plan := pending.result().plan) is not None and plan.object_id > 0:
            ids.append(plan.object_id)
    bb.to_release, bb.orphans = (), tuple(waiting)
    return tuple(dict.fromkeys(ids))


class DataToBlackboard(_Behaviour):
    """Copies the clock, the joint state and the gripper state onto the blackboard."""

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Data to blackboard', ports, config,
                         writes=('now_s', 'joint_state', 'gripper'))

    def update(self) -> Status:
        self.bb.now_s = self.ports.clock.now_s()
        self.bb.joint_state = self.ports.robot.joint_state()
        self.bb.gripper = self.ports.gripper.status()
        return Status.SUCCESS


class HoldWhileStopped(_Behaviour):
    """RUNNING while the executor's protective stop is latched, SUCCESS otherwise.

    Placed before the work, it keeps the tree from requesting or sending any plan while the
    stop lasts (the executor would refuse them all); the pipelined plan is dropped, since it
    was planned for a time that passes during the stop. After the reset the tree sorts again
    from where the robot stands.
    """

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Hold while stopped', ports, config,
                         writes=('next_plan', 'next_for', 'next_request', 'next_execution',
                                 'to_release', 'orphans', 'stats'))
        self._latched = False

    def update(self) -> Status:
        reason = self.ports.safety.protective_stop()
        if reason is None:
            self._latched = False
            self.feedback_message = ''
            return Status.SUCCESS
        if not self._latched:
            self._latched = True
            self.bb.stats['protective_stops'] += 1
            drop_pipelined(self.bb)
        self.feedback_message = f'protective stop latched ({reason}): waiting for a reset'
        return Status.RUNNING


class PrefetchNextPlan(_Behaviour):
    """While a plan runs, asks for the next one once its end is ``prefetch_lead_s`` away (the
    later the request, the more of the stream the scheduler sees): from its end state, at its
    end time; with ``queue_next_plan`` sends it to the executor at once, to wait behind the
    running one.

    Always SUCCESS: it only starts requests and files their answers on the blackboard.
    """

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Prefetch next plan', ports, config,
                         reads=('now_s', 'plan', 'plan_serial', 'plan_execution', 'excluded',
                                'handover_lag_s'),
                         writes=('next_plan', 'next_for', 'next_request', 'next_execution',
                                 'to_release', 'orphans'))
        self._asked_for = -1
        self._retry_at_s = 0.0

    def update(self) -> Status:
        request = self.bb.next_request
        if request is not None and request[1].done():
            serial, pending = request
            self.bb.next_request = None
            reply: PlanReply = pending.result()
            if reply.plan is not None:
                abandon(self.bb, self.bb.next_plan)  # one made for an earlier plan, never taken
                self.bb.next_plan, self.bb.next_for = reply.plan, serial
                self.feedback_message = f'next plan: object {reply.plan.object_id}'
                execution = self.bb.plan_execution
                if self.config.queue_next_plan and serial == self.bb.plan_serial and \
                        execution is not None and not execution.done():
                    # Only behind the plan it was made for, while that one still runs (not
                    # behind the way home after it failed: the plan starts at its end state).
                    self.bb.next_execution = self.ports.executor.execute(reply.plan)
            else:
                self._retry_at_s = self.bb.now_s + self.config.retry_period_s
                self.feedback_message = f'no next plan: {reply.reason}'
        # The plan's own execution: never the way home of a recovery, which starts nowhere
        # near the failed plan's end state.
        running = self.bb.plan_execution is not None and not self.bb.plan_execution.done()
        serial = self.bb.plan_serial
        plan = self.bb.plan
        if running and self.bb.next_request is None and self.bb.next_for != serial and \
                (self._asked_for != serial or self.bb.now_s >= self._retry_at_s) and \
                self.bb.now_s >= plan.end_time_s - self.config.prefetch_lead_s:
            self._asked_for = serial
            self._retry_at_s = float('inf')
            exclude = tuple(sorted({*self.bb.excluded, plan.object_id}))
            self.bb.next_request = (serial, self.ports.planner.request(
                plan.end_state, plan.end_time_s + self.handover_s(), exclude,
                release_object_ids=take_releases(self.bb)))
            self.feedback_message = f'asked for the plan after object {plan.object_id}'
        return Status.SUCCESS


    def handover_s(self) -> float:
        """Start of the next plan after this one's end: the configured margin, or, when the
        next goal goes only after this one's result, more if the measured handover lag (result
        to next goal, sim time) needs it. The lag is wall time on the graph's round trips, so in
        sim time it grows with the real-time factor."""
        if self.config.queue_next_plan:
            return self.config.handover_margin_s
        return max(self.config.handover_margin_s,
                   self.config.handover_lag_factor * self.bb.handover_lag_s)


class ObtainPlan(_Behaviour):
    """Takes the pipelined plan when it is still in time, else asks for a fresh one.

    RUNNING until a plan that starts in the future is on the blackboard; retries (after
    ``retry_period_s``) when the scheduler has none, and re-asks after ``request_timeout_s``.
    With ``wait_at_home``, a robot with no plan first moves to its home (above the belt) and
    waits there: from a bin, the approach to a piece entering the workspace takes most of the
    piece's time in reach, from home a fraction of it.
    """

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Obtain plan', ports, config,
                         reads=('now_s', 'joint_state', 'excluded', 'last_succeeded',
                                'next_request'),
                         writes=('plan', 'plan_serial', 'next_plan', 'next_for', 'stats',
                                 'to_release', 'orphans',
                                 'next_execution'))
        self._pending: Pending[PlanReply] | None = None
        self._asked_s = 0.0
        self._retry_at_s = 0.0
        self._homing: ExecutionHandle | None = None
        self._home_serial = -1
        """``plan_serial`` when the robot last reached home (it is there until the next plan)."""

    def initialise(self) -> None:
        self._orphan()
        self._retry_at_s = 0.0
        self._homing = None

    def _orphan(self) -> None:
        """Stop waiting for the request out, if any (its plan, if it brings one, is
        released)."""
        if self._pending is not None:
            self.bb.orphans = (*self.bb.orphans, self._pending)
            self._pending = None

    def update(self) -> Status:
        now_s = self.bb.now_s
        if self._take_pipelined(now_s):
            return Status.SUCCESS
        if self._homing is not None:
            if not self._homing.done():
                self.feedback_message = 'no plan: moving home to wait there'
                return Status.RUNNING
            outcome = self._homing.result().outcome
            self._homing = None
            if outcome is Outcome.SUCCEEDED:
                self._home_serial = self.bb.plan_serial
                self.bb.stats['waits_at_home'] += 1
            self._retry_at_s = now_s  # ask again at once, from where the robot now is
        request = self.bb.next_request
        if request is not None and request[0] == self.bb.last_succeeded:
            self.feedback_message = 'waiting for the pipelined plan'
            return Status.RUNNING
        if self._pending is not None and self._pending.done():
            reply = self._pending.result()
            self._pending = None
            if reply.plan is not None and reply.plan.start_time_s > now_s:
                drop_queued(self.bb)  # ExecutePlan runs this plan, not one queued earlier
                self._accept(reply.plan)
                return Status.SUCCESS
            abandon(self.bb, reply.plan)
            self.feedback_message = f'no plan: {reply.reason or "it starts in the past"}'
            self._retry_at_s = now_s + self.config.retry_period_s
            if self.config.wait_at_home and self._home_serial != self.bb.plan_serial and \
                    self.bb.joint_state is not None:
                self._homing = self.ports.executor.go_home(self.bb.joint_state)
                return Status.RUNNING
        if self._pending is not None and now_s - self._asked_s > self.config.request_timeout_s:
            self.feedback_message = 'the scheduler did not answer; asking again'
            self._orphan()
        if self._pending is None and now_s >= self._retry_at_s and \
                self.bb.joint_state is not None:
            self._asked_s = now_s
            self._pending = self.ports.planner.request(
                self.bb.joint_state, now_s + self.config.plan_lead_s, tuple(self.bb.excluded),
                release_object_ids=take_releases(self.bb))
            self.feedback_message = 'asked for a plan'
        elif self._pending is None:
            self.feedback_message = 'waiting to ask again'
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self._homing is not None and \
                not self._homing.done():
            self._homing.cancel()

    def _take_pipelined(self, now_s: float) -> bool:
        plan, made_for = self.bb.next_plan, self.bb.next_for
        if plan is None:
            return False
        self.bb.next_plan, self.bb.next_for = None, -1
        queued: ExecutionHandle | None = self.bb.next_execution
        if made_for != self.bb.last_succeeded or plan.object_id in self.bb.excluded:
            self.feedback_message = 'dropped a pipelined plan made for another plan'
            drop_queued(self.bb)
            abandon(self.bb, plan)
            return False
        if queued is not None and queued.done() and \
                queued.result().outcome in NO_MOTION_OUTCOMES:
            # Refused before it moved (late, or the queue was full): ask afresh.
            self.bb.next_execution = None
            abandon(self.bb, plan)
            self.feedback_message = (f'the executor refused the pipelined plan: '
                                     f'{queued.result().outcome.name}')
            return False
        if queued is not None:
            self.bb.stats['pipelined'] += 1
            self._accept(plan)  # already at the executor: ExecutePlan takes its handle
            return True
        if plan.start_time_s - now_s < self.config.min_start_lead_s:
            self.feedback_message = (f'dropped a pipelined plan starting in '
                                     f'{plan.start_time_s - now_s:.3f} s: too late')
            abandon(self.bb, plan)
            return False
        self.bb.stats['pipelined'] += 1
        self._accept(plan)
        return True

    def _accept(self, plan: Any) -> None:
        self.bb.plan = plan
        self.bb.plan_serial += 1
        self.feedback_message = f'plan for object {plan.object_id} at {plan.start_time_s:.2f} s'


class ExecutePlan(_Behaviour):
    """Runs the plan on the executor (or takes its execution, queued there by the prefetch);
    SUCCESS when it SUCCEEDED, FAILURE with the outcome.

    Cancels the execution when stopped from outside (e.g. a failed grasp check) or when it has
    not ended ``execute_margin_s`` after the plan's end.
    """

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Execute plan', ports, config, reads=('now_s', 'plan'),
                         writes=('execution', 'plan_execution', 'report', 'failure',
                                 'next_execution'))
        self._execution: ExecutionHandle | None = None

    def initialise(self) -> None:
        self.bb.report = None
        queued, self.bb.next_execution = self.bb.next_execution, None
        self._execution = queued if queued is not None else \
            self.ports.executor.execute(self.bb.plan)
        self.bb.execution = self.bb.plan_execution = self._execution

    def update(self) -> Status:
        execution = self._execution
        assert execution is not None  # set by initialise
        if not execution.done():
            if self.bb.now_s > self.bb.plan.end_time_s + self.config.execute_margin_s:
                execution.cancel()
                self.bb.failure = 'execution overdue'
                self.feedback_message = self.bb.failure
                return Status.FAILURE
            self.feedback_message = f'segment {execution.segment() or "?"}'
            return Status.RUNNING
        report = execution.result()
        self.bb.report = report
        self.feedback_message = f'{report.outcome.name}: {report.message}'
        if report.outcome is Outcome.SUCCEEDED:
            return Status.SUCCESS
        self.bb.failure = report.outcome.name
        return Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        # Its own execution: once the tree recovers, the blackboard's is the way home.
        execution = self._execution
        if new_status is Status.INVALID and execution is not None and not execution.done():
            execution.cancel()


class VerifyGrasp(_Behaviour):
    """After the tracking segment, the gripper must hold the object: else FAILURE.

    RUNNING until the execution is past the grasp by ``grasp_verify_delay_s``; then SUCCESS
    when the gripper state shows the object held, FAILURE (a missed grasp) when a gripper state
    stamped after the grasp was seen shows nothing held.
    """

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Verify grasp', ports, config,
                         reads=('now_s', 'execution', 'gripper', 'plan_serial'),
                         writes=('failure', 'stats', 'grasp_held_for'))
        self._since_s: float | None = None

    def initialise(self) -> None:
        self._since_s = None

    def update(self) -> Status:
        execution = self.bb.execution
        if execution is None or execution.segment() not in AFTER_GRASP_SEGMENTS:
            self.feedback_message = 'waiting for the grasp'
            return Status.RUNNING
        if self._since_s is None:
            self._since_s = self.bb.now_s
        if self.bb.now_s - self._since_s < self.config.grasp_verify_delay_s:
            return Status.RUNNING
        gripper = self.bb.gripper
        if gripper is not None and gripper.object_held:
            self.feedback_message = 'object held'
            self.bb.grasp_held_for = self.bb.plan_serial
            return Status.SUCCESS
        if gripper is None or gripper.stamp_s < self._since_s:
            # Only a state from after the grasp can say it missed: topics lag the action.
            self.feedback_message = 'waiting for a gripper state newer than the grasp'
            return Status.RUNNING
        self.bb.failure = 'missed grasp'
        self.bb.stats['missed_grasps'] += 1
        self.feedback_message = 'missed grasp: the gripper holds nothing'
        return Status.FAILURE


class VerifyPlaced(_Behaviour):
    """The plan succeeded and the gripper let go: the object is placed. Counted as sorted
    when the grasp was seen held; a plan that ended before any gripper state newer than its
    grasp arrived (the topic lagging the action) counts as ``placed_unverified``."""

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Verify placed', ports, config,
                         reads=('now_s', 'plan', 'plan_serial', 'report', 'gripper',
                                'grasp_held_for'),
                         writes=('failure', 'stats', 'attempts', 'last_succeeded',
                                 'handover_lag_s'))

    def update(self) -> Status:
        # The executor's result carries the gripper's answer to the last command (the
        # release), which is newer than any /gripper/state the tree may have seen.
        report = self.bb.report
        held = report.object_held if report is not None else bool(
            self.bb.gripper is not None and self.bb.gripper.object_held)
        if held:
            self.bb.failure = 'object still held after the place'
            self.feedback_message = self.bb.failure
            return Status.FAILURE
        # no evidence of a miss is no miss, but no evidence of the grasp either: such a plan
        # counts apart from the sorted ones
        verified = self.bb.grasp_held_for == self.bb.plan_serial
        self.bb.stats['sorted' if verified else 'placed_unverified'] += 1
        # How late after the plan's end the tree learns of it: the next pipelined plan's
        # goal goes out now and needs as long again to arrive. A decaying maximum follows
        # the graph's speed without forgetting one slow round trip at once.
        lag_s = max(0.0, self.bb.now_s - self.bb.plan.end_time_s)
        self.bb.handover_lag_s = max(lag_s, self.config.handover_lag_decay *
                                     self.bb.handover_lag_s)
        self.bb.attempts.pop(self.bb.plan.object_id, None)
        self.bb.last_succeeded = self.bb.plan_serial
        self.feedback_message = f'object {self.bb.plan.object_id} placed'
        return Status.SUCCESS


class AwaitStopped(_Behaviour):
    """Waits until the failed execution has really ended (the executor is free again)."""

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Await stopped', ports, config, reads=('execution',),
                         writes=('report',))

    def update(self) -> Status:
        execution = self.bb.execution
        if execution is not None and not execution.done():
            return Status.RUNNING
        if execution is not None:
            self.bb.report = execution.result()
        return Status.SUCCESS


class NoteFailure(_Behaviour):
    """Counts the failed attempt; past ``max_attempts`` the object is skipped (excluded)."""

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Note failure', ports, config,
                         reads=('plan', 'failure', 'plan_serial', 'grasp_held_for'),
                         writes=('attempts', 'excluded', 'stats', 'next_plan', 'next_for',
                                 'to_release', 'orphans',
                                 'next_execution', 'next_request', 'plan_execution'))

    def update(self) -> Status:
        # A pipelined plan starts where the failed one should have ended: worthless now, and
        # so is the answer to a request still out for one; none is asked for until the next
        # plan runs.
        drop_pipelined(self.bb)
        self.bb.plan_execution = None
        self.bb.stats['failed'] += 1
        plan = self.bb.plan
        if plan is None:
            return Status.SUCCESS
        attempts = self.bb.attempts.get(plan.object_id, 0) + 1
        self.bb.attempts[plan.object_id] = attempts
        if attempts >= self.config.max_attempts and plan.object_id not in self.bb.excluded:
            self.bb.excluded = (*self.bb.excluded, plan.object_id)
            self.bb.stats['skipped'] += 1
            self.feedback_message = f'skipping object {plan.object_id} after {attempts} tries'
        elif self.bb.grasp_held_for != self.bb.plan_serial:
            # never lifted: it rides on where the camera saw it going, so plan it again (once
            # held and lost, where it fell is unknown)
            abandon(self.bb, plan)
            self.bb.stats['retried'] += 1
            self.feedback_message = f'object {plan.object_id}: attempt {attempts} failed'
        else:
            self.feedback_message = (f'object {plan.object_id}: attempt {attempts} failed '
                                     'after the grasp held')
        return Status.SUCCESS


class Release(_Behaviour):
    """Opens the gripper / vents the vacuum, so nothing half-grasped is carried along."""

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Release', ports, config)
        self._pending: Pending[bool] | None = None

    def initialise(self) -> None:
        self._pending = self.ports.gripper.release()

    def update(self) -> Status:
        if self._pending is None or not self._pending.done():
            return Status.RUNNING
        ok = self._pending.result()
        self.feedback_message = 'released' if ok else 'release refused'
        return Status.SUCCESS if ok else Status.FAILURE


class ReturnHome(_Behaviour):
    """Moves the robot home after a failure that moved it; SUCCESS at once otherwise."""

    def __init__(self, ports: Ports, config: SortingConfig) -> None:
        super().__init__('Return home', ports, config, reads=('joint_state', 'report'),
                         writes=('execution',))
        self._handle: ExecutionHandle | None = None
        self._needed = True

    def initialise(self) -> None:
        self._handle = None
        report = self.bb.report
        self._needed = report is None or report.outcome not in NO_MOTION_OUTCOMES
        if self._needed and self.bb.joint_state is not None:
            self._handle = self.ports.executor.go_home(self.bb.joint_state)
            self.bb.execution = self._handle

    def update(self) -> Status:
        if not self._needed:
            self.feedback_message = 'the robot did not move'
            return Status.SUCCESS
        if self._handle is None:
            self.feedback_message = 'no joint state to plan the way home from'
            return Status.FAILURE
        if not self._handle.done():
            return Status.RUNNING
        report = self._handle.result()
        self.feedback_message = f'home: {report.outcome.name}'
        return Status.SUCCESS if report.outcome is Outcome.SUCCEEDED else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self._handle is not None and \
                not self._handle.done():
            self._handle.cancel()
