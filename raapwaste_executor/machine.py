"""The execution of one plan as a state machine, driven by events from the node.

The node feeds events — the clock (:meth:`PlanExecution.tick`), joint states, controller and
gripper answers, cancel and protective stop — and carries out the returned commands:
:class:`SendSegment` (forward segment ``index`` of the original message, unchanged),
:class:`CommandGripper`, :class:`StopMotion` (cancel the controller goal and hold) and, last,
:class:`Finished`. Nothing here blocks or reads a clock, so every path is a plain unit test.

Phases: WAITING for the start time → MOVING a segment → the next segment → (VERIFYING) → DONE.

When the next segment goes out: a segment whose trajectory carries its absolute start time
(``header.stamp``) is on the plan's timeline, so it is sent ``segment_send_lead_s`` before that
time, while the previous segment still runs, without waiting for its result: the controller
keeps following the running trajectory until the new one's stamp and then continues on it
(the sim's ``controller.splice_at_start_time``), so the goal's round trip is off the timeline
instead of leaving the tool standing still while the object rides on. The superseded segment's
result (preempted) is ignored; it counts as completed once the clock passes its end. One goal
is in flight at a time: a segment goes out only once the controller has accepted the one
before (or that one's result is in), so the controller takes them in order. Segments without a
stamp start on receipt, so each is sent once the previous one's result is in.

Gripper commands are timed on the controller's clock, as a robot controller schedules its tool
I/O with the motion. A segment's gripper command is for its end on the timeline, the
*boundary* (the next, stamped segment's start): it goes out ``segment_send_lead_s`` before
it, just after the goal of the segment that starts there, with ``execute_at_s`` = the
boundary, and the sim applies it at the step that reaches that time, so the service's round
trip is off the timeline as the goals' is. The initial command goes out the same lead before
the plan's start, for the start. With a lead of 0 (or a time already reached) a command goes
out at its time with ``execute_at_s`` 0: at once, as without timing. Before an unstamped
segment (it starts on receipt) the boundary is the previous one's result: the command goes out
then, at once. Motion never waits for the gripper's answers; they are awaited in the
background, each within ``gripper_timeout_s`` of its sending; a refusal or silence is
GRIPPER_FAILED. Every stop of a plan that sent a timed command also sends a *clear*
(:class:`CommandGripper` with ``clear_queued``, action NONE, at once): the commands it queued
are void, as the triggers of a stopped motion are. A segment running past
``scaling × expected + margin`` (+ ``result_latency_s``, the way back of its result) from its
start (its stamp, or its acceptance if later) is TIMED_OUT; a tracking error beyond the
threshold is ABORTED_ON_DISTURBANCE; both stop the robot at once. Feedback names the segment
the timeline is in, not the last one sent ahead.

Whether the object is still held at the end: a gripper's answer to a command is its state right
after the command, before it has actuated (a vented cup still holds for its release time), and
for a queued command the state before it is even applied (``GripperReply.queued``). With
``verify_held`` the execution therefore ends in VERIFYING until a gripper state (fed with
:meth:`PlanExecution.on_gripper_state`) stamped at or after the last segment's end says what is
held; without one within ``gripper_timeout_s`` the last answer stands.

A plan queued behind this one (the next pipelined plan, :class:`~raapwaste_executor.plan_queue.
PlanQueue`) begins once every segment here is with the controller (:attr:`PlanExecution.
ready_for_successor`): its start state is this plan's last point, and its first segment goes
out the send lead before its start, as a later segment of one plan would. This plan is then
*handed over* (:meth:`PlanExecution.hand_over`): its last segment counts as completed once the
clock passes its end (its result may be the preemption by the successor's first segment), and
from its end on the arm is the successor's to follow, not this plan's to hold. So neither the
result's way back nor the next goal's is on the timeline between two plans. A stamped last
segment's gripper command (the release) is timed for that segment's end, as any boundary's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from raapwaste_executor.config import ExecutorConfig
from raapwaste_executor.records import GripperReply, JointStateSample, Outcome
from raapwaste_executor.tracking import tracking_error_rad
from raapwaste_executor.validation import check_plan
from raapwaste_robots.limits import RobotLimits
from raapwaste_robots.plans import GripperAction, GripperCommand, Plan, Trajectory


class Phase(Enum):
    """Where the execution is."""

    NEW = 'new'
    """Not begun."""
    WAITING = 'waiting'
    """Accepted, waiting for the plan's start time."""
    MOVING = 'moving'
    """A segment is with the controller."""
    VERIFYING = 'verifying'
    """All segments done; waiting for a gripper state stamped after the end."""
    DONE = 'done'
    """Finished; the outcome is set."""


@dataclass(frozen=True)
class SendSegment:
    """Forward segment ``index`` to the controller, unchanged."""

    index: int


@dataclass(frozen=True)
class CommandGripper:
    """Send this command to the gripper, to act at ``execute_at_s`` on the controller's clock
    (0: at once); ``clear_queued`` first drops every command queued before (a stopped plan's)."""

    command: GripperCommand
    execute_at_s: float = 0.0
    clear_queued: bool = False


@dataclass(frozen=True)
class StopMotion:
    """Cancel the controller goal and hold ``hold_positions`` (None: unknown, cancel only)."""

    joint_names: tuple[str, ...]
    hold_positions: tuple[float, ...] | None
    reason: str


@dataclass(frozen=True)
class Finished:
    """The execution ended with ``outcome``."""

    outcome: Outcome
    message: str


Command = SendSegment | CommandGripper | StopMotion | Finished


@dataclass(frozen=True)
class Feedback:
    """What the action reports while it runs."""

    segment: str
    segment_index: int
    tracking_error_rad: float
    time_to_start_s: float


class PlanExecution:
    """One plan from acceptance to outcome.

    Args:
        plan: The plan.
        config: Timeouts, tolerances, thresholds.
        verify_held: End in VERIFYING until a gripper state stamped after the end says whether
            the object is held (the node feeds ``/gripper/state``); else the last gripper
            answer stands.
        limits: The robot's joint limits the plan must keep (None: not checked).
    """

    def __init__(self, plan: Plan, config: ExecutorConfig, verify_held: bool = False,
                 limits: RobotLimits | None = None) -> None:
        self.plan = plan
        self.config = config
        self.limits = limits
        self.verify_held = verify_held
        self.phase = Phase.NEW
        self.outcome: Outcome | None = None
        self.message = ''
        self.object_held = False
        self.max_tracking_error_rad = 0.0
        self._sent = 0  # segments sent to the controller; the last one sent is the current
        self._accepted = -1  # the last segment the controller accepted
        self._result_in = False  # the current segment's result arrived (successful)
        self._completed: set[int] = set()  # segments that reached their end
        self._gripped: set[int] = set()  # segments whose end-of-segment command was issued
        self._segment_start_s = 0.0
        self._grips_pending: list[tuple[CommandGripper, float]] = []  # (sent, when), in order
        self._timed_sent = False  # a command went out for a later time: a stop clears the queue
        self._verify_after_s = math.inf
        self._state: JointStateSample | None = None
        self._error_rad = 0.0
        self._now_s = -math.inf
        self._initial_sent = False
        self._handed_over = False  # a successor's first segment takes the controller at the end
        self._after_predecessor = False  # begun behind a running plan: track from the start on
        self.time_slack_s = config.tracking_time_slack_s
        """Slack of the tracking comparison, s; the node widens it with the real-time factor."""
        self.result_latency_s = 0.0
        """Allowance for a segment result's way back on top of its deadline, s: the node sets
        it from the real-time factor (the round trip is wall time; in process it is 0)."""

    @property
    def done(self) -> bool:
        return self.phase is Phase.DONE

    @property
    def ready_for_successor(self) -> bool:
        """Every segment is with the controller, the last one stamped and accepted: a plan
        queued behind this one may begin (the controller takes its segments after these)."""
        n = len(self.plan.segments)
        return self.phase in (Phase.MOVING, Phase.WAITING, Phase.VERIFYING) and \
            self._sent >= n and self._stamped(n - 1) and \
            (self._accepted >= n - 1 or self._result_in)

    @property
    def end_time_s(self) -> float:
        """The plan's end on its timeline (its last segment's end), s."""
        n = len(self.plan.segments)
        return self._due_s(n - 1) + self.plan.segments[-1].trajectory.duration_s

    def final_state(self) -> JointStateSample:
        """The state predicted at the plan's end: its last point, with its velocities (a plan
        that ends moving hands the arm over in motion), stamped with the end time: a
        successor's start state."""
        trajectory = self.plan.segments[-1].trajectory
        last = trajectory.points[-1]
        velocities = last.velocities or (0.0,) * len(last.positions)
        return JointStateSample(trajectory.joint_names, last.positions, tuple(velocities),
                                self.end_time_s)

    def hand_over(self) -> None:
        """A successor takes the controller from this plan's end (see the module doc)."""
        self._handed_over = True

    @property
    def segments_completed(self) -> int:
        """Segments that reached their end: their result, or the clock past their end on the
        timeline with the next one sent."""
        return len(self._completed)

    @property
    def segment_index(self) -> int:
        """The segment being executed (on the timeline, not the last one sent ahead), or the
        next to send."""
        if not self._running():
            return self._sent
        index = self._sent - 1
        while index > 0 and self._now_s < self.plan.segments[index].trajectory.start_time_s:
            index -= 1
        return index

    def feedback(self) -> Feedback:
        # 'waiting' only before the plan starts: between two segments the plan is under way.
        waiting = self.phase is Phase.NEW or (self.phase is Phase.WAITING and self._sent == 0) \
            or self._now_s < self.plan.start_time_s
        index = self.segment_index
        name = 'waiting' if waiting else self.plan.segments[
            min(index, len(self.plan.segments) - 1)].name
        return Feedback(name, index, self._error_rad,
                        max(0.0, self.plan.start_time_s - self._now_s) if waiting else 0.0)

    # --- events -------------------------------------------------------------------------

    def begin(self, now_s: float, state: JointStateSample | None,
              after_predecessor: bool = False) -> list[Command]:
        """Check the plan against the clock and the measured state; start waiting.

        ``after_predecessor``: ``state`` is the end of the plan still running before this one
        (:meth:`final_state`), so the arm is checked against this plan only from its start.
        """
        self._now_s = now_s
        self._state = None if after_predecessor else state
        self._after_predecessor = after_predecessor
        refusal = check_plan(self.plan, now_s, state, self.config.start_tolerance_rad,
                             self.limits, self.config.start_velocity_tolerance_rps)
        if refusal is not None:
            return self._finish(*refusal)
        self.phase = Phase.WAITING
        return self._advance(now_s)

    def tick(self, now_s: float) -> list[Command]:
        """The clock moved: start when due, check deadlines."""
        self._now_s = max(self._now_s, now_s)
        if self._grips_pending and \
                now_s - self._grips_pending[0][1] > self.config.gripper_timeout_s:
            return self._stop(Outcome.GRIPPER_FAILED, (
                f'gripper did not answer {self._grips_pending[0][0].command.action.name} '
                f'within {self.config.gripper_timeout_s} s'))
        if self._running():
            index = self._sent - 1
            expected_s = self.plan.segments[index].trajectory.duration_s
            limit_s = self.config.segment_deadline_s(expected_s) + self.result_latency_s
            if now_s - self._segment_start_s > limit_s:
                return self._stop(Outcome.TIMED_OUT, (
                    f'segment {index} ({self.plan.segments[index].name!r}) ran '
                    f'{now_s - self._segment_start_s:.3f} s, allowed {limit_s:.3f} s '
                    f'({self.config.timeout_scaling} x {expected_s:.3f} s + '
                    f'{self.config.timeout_margin_s} s + {self.result_latency_s:.3f} s '
                    'latency)'))
        if self.phase is Phase.VERIFYING and \
                now_s - self._verify_after_s > self.config.gripper_timeout_s:
            return self._finish(Outcome.SUCCEEDED, (
                f'{self.segments_completed} segments executed (no gripper state after the '
                'end: object_held from the last gripper answer)'))
        return self._advance(now_s)

    def on_joint_state(self, state: JointStateSample, now_s: float) -> list[Command]:
        """A measured joint state: check the tracking error against the reference."""
        self._state = state
        self._now_s = max(self._now_s, now_s)
        # Compare with the desired state at the time the state was *measured* (its stamp, sim
        # time), not at its receipt: a state that travelled 50 ms is 50 ms old.
        measured_s = state.stamp_s if state.stamp_s > 0.0 else now_s
        if (self._after_predecessor and measured_s < self.plan.start_time_s) or \
                (self._handed_over and measured_s >= self.end_time_s):
            return []  # the arm follows the plan before / after this one then
        reference = self._reference(measured_s)
        if reference is None:
            return []
        index, trajectory, t_s = reference
        self._error_rad = tracking_error_rad(trajectory, t_s, state, self.time_slack_s)
        if math.isfinite(self._error_rad):
            self.max_tracking_error_rad = max(self.max_tracking_error_rad, self._error_rad)
        if self._error_rad > self.config.disturbance_threshold_rad:
            return self._stop(Outcome.ABORTED_ON_DISTURBANCE, (
                f'tracking error {self._error_rad:.4f} rad in segment {index} '
                f'({self.plan.segments[index].name!r}, {t_s:.3f} s of '
                f'{trajectory.duration_s:.3f} s) exceeds '
                f'{self.config.disturbance_threshold_rad} rad'))
        return []

    def on_controller_accepted(self, index: int, now_s: float) -> list[Command]:
        """The controller accepted segment ``index``: its duration counts from its start (its
        stamp, or now for one that starts on receipt); the next segment may go out."""
        if self.done or index >= self._sent:
            return []
        self._now_s = max(self._now_s, now_s)
        self._accepted = max(self._accepted, index)
        if self._running() and index == self._sent - 1:
            stamp_s = self.plan.segments[index].trajectory.start_time_s
            self._segment_start_s = max(self._segment_start_s, now_s, stamp_s)
        return self._advance(now_s)

    def on_controller_result(self, index: int, success: bool, message: str,
                             now_s: float) -> list[Command]:
        """The controller finished (or rejected) segment ``index``."""
        if self.done or index >= self._sent:
            return []  # an answer for a goal we never sent, or the execution is over
        if index < self._sent - 1:
            # Superseded: the next segment went out ahead of this one's end. Its success
            # counts; its failure is the preemption by that very next segment (the controller
            # follows it to its end all the same; the tracking monitor watches the motion).
            if success:
                self._completed.add(index)
            return []
        if self._result_in:
            return []
        if not success and self._handed_over:
            return []  # preempted by the successor's first segment; done by the clock
        if not success:
            return self._stop(Outcome.CONTROLLER_FAILED,
                              f'controller failed segment {index} '
                              f'({self.plan.segments[index].name!r}): {message}')
        self._result_in = True
        self._completed.add(index)
        self.phase = Phase.WAITING
        return self._end_grip(index, now_s, self._boundary_s(index)) + self._advance(now_s)

    def on_gripper_result(self, reply: GripperReply, now_s: float,
                          sent: CommandGripper | None = None) -> list[Command]:
        """The gripper answered the command ``sent`` (None: the oldest outstanding one)."""
        if not self._grips_pending or self.done:
            return []
        at = next((i for i, (c, _) in enumerate(self._grips_pending) if c == sent), 0)
        command = self._grips_pending.pop(at)[0].command
        # The answer is the state right after the command, before the gripper has actuated:
        # after a grasp it is the best evidence there is until a later state (after a queued
        # one, none: it predates the grasp); after an acknowledged release it still reads
        # "held" for the release time, so it is none.
        if command.action == GripperAction.GRASP and not reply.queued:
            self.object_held = reply.object_held
        elif reply.success:
            self.object_held = False
        if not reply.success:
            return self._stop(Outcome.GRIPPER_FAILED, f'gripper refused: {reply.message}')
        return self._advance(now_s)

    def on_gripper_state(self, object_held: bool, stamp_s: float) -> list[Command]:
        """A gripper state (``/gripper/state``) measured at ``stamp_s``: once every segment is
        done, the first one stamped at or after the end says whether the object is held."""
        if self.phase is not Phase.VERIFYING or stamp_s < self._verify_after_s:
            return []
        self.object_held = object_held
        return self._finish(Outcome.SUCCEEDED, f'{self.segments_completed} segments executed')

    def cancel(self, reason: str = 'cancelled by the client') -> list[Command]:
        """The client cancelled: stop and end CANCELLED."""
        return self._stop(Outcome.CANCELLED, reason)

    def protective_stop(self, reason: str) -> list[Command]:
        """A protective stop: stop and end PROTECTIVELY_STOPPED."""
        return self._stop(Outcome.PROTECTIVELY_STOPPED, f'protective stop: {reason}')

    # --- internals ----------------------------------------------------------------------

    def _running(self) -> bool:
        """A segment is with the controller and its result is not in."""
        return self.phase is Phase.MOVING and self._sent > 0 and not self._result_in

    def _reference(self, t_s: float) -> tuple[int, Trajectory, float] | None:
        """The segment the robot should follow at ``t_s``, its trajectory and the time along it.

        A state measured before the current segment's stamp belongs to the segment before it
        (the current one may have gone out early, or the state may have been on its way).
        """
        if self._sent == 0:
            return None
        index = self._sent - 1
        if self._running():
            while index > 0 and 0.0 < t_s < self.plan.segments[index].trajectory.start_time_s:
                index -= 1
            trajectory = self.plan.segments[index].trajectory
            origin_s = trajectory.start_time_s or self._segment_start_s
            return index, trajectory, t_s - origin_s
        # Between segments the robot must stay at the last segment's end.
        trajectory = self.plan.segments[index].trajectory
        return index, trajectory, trajectory.duration_s

    def _stamped(self, index: int) -> bool:
        return self.plan.segments[index].trajectory.start_time_s > 0.0

    def _due_s(self, index: int) -> float:
        """Segment ``index``'s start on the plan's timeline."""
        return self.plan.start_time_s + self.plan.segments[index].t_offset_s

    def _send_time_s(self, index: int) -> float:
        """When segment ``index`` may go out (the previous one's acceptance or result may be
        needed too): a stamped one ``segment_send_lead_s`` before its start."""
        due_s = self._due_s(index)
        return due_s - self.config.segment_send_lead_s if self._stamped(index) else due_s

    def _boundary_s(self, index: int) -> float:
        """Segment ``index``'s end on the timeline: the next, stamped segment's start, or for
        a stamped last segment its own end (0: none, its result)."""
        n = len(self.plan.segments)
        if index + 1 < n:
            return self._due_s(index + 1) if self._stamped(index + 1) else 0.0
        return self.end_time_s if self._stamped(index) else 0.0

    def _advance(self, now_s: float) -> list[Command]:
        """Issue each segment when due, and the initial gripper command and each segment's
        gripper command the send lead before their time, for that time."""
        if self.phase not in (Phase.WAITING, Phase.MOVING):
            return []
        commands: list[Command] = []
        lead_s = self.config.segment_send_lead_s if self._stamped(0) else 0.0
        if not self._initial_sent and now_s >= self.plan.start_time_s - lead_s:
            self._initial_sent = True  # issued once, for the start time
            if self.plan.initial_gripper_command.action != GripperAction.NONE:
                commands += self._grip(self.plan.initial_gripper_command, now_s,
                                       self.plan.start_time_s)
        self._boundaries(now_s)
        n = len(self.plan.segments)
        if self._handed_over and self._running() and self._sent >= n and \
                now_s >= self.end_time_s:
            # Its result may never be a success (the successor preempts it): the clock says.
            self._result_in = True
            self._completed.add(n - 1)
            self.phase = Phase.WAITING
        while self._sent < n and now_s >= self._send_time_s(self._sent):
            index = self._sent
            if index > 0 and not self._result_in and (
                    not self._stamped(index) or self._accepted < index - 1):
                # Unstamped: it starts on receipt, so only after the previous one has ended.
                # Stamped: one goal in flight at a time, so the controller takes them in order.
                break
            self._sent += 1
            self._result_in = False
            self.phase = Phase.MOVING
            self._segment_start_s = max(now_s, self.plan.segments[index].trajectory.start_time_s)
            commands.append(SendSegment(index))
        commands += self._boundary_grips(now_s)  # after the goal that starts at the boundary
        if self._sent >= n and self._result_in and not self._grips_pending \
                and self._initial_sent:
            if self.verify_held:
                self.phase = Phase.VERIFYING
                self._verify_after_s = now_s
                return commands
            return commands + self._finish(Outcome.SUCCEEDED,
                                           f'{self.segments_completed} segments executed')
        return commands

    def _boundaries(self, now_s: float) -> None:
        """At each sent segment's end on the timeline (the next, stamped segment's start), it
        is completed once the next one was sent (handed over to it)."""
        for index in range(min(self._sent, len(self.plan.segments)) - 1):
            if self._stamped(index + 1) and now_s >= self._due_s(index + 1):
                self._completed.add(index)

    def _boundary_grips(self, now_s: float) -> list[Command]:
        """Each sent segment's gripper command, ``segment_send_lead_s`` before its end on the
        timeline (the next, stamped segment's start), for that time."""
        commands: list[Command] = []
        for index in range(self._sent):
            boundary_s = self._boundary_s(index)
            if boundary_s > 0.0 and now_s >= boundary_s - self.config.segment_send_lead_s:
                commands += self._end_grip(index, now_s, boundary_s)
        return commands

    def _end_grip(self, index: int, now_s: float, execute_at_s: float = 0.0) -> list[Command]:
        """Segment ``index``'s gripper command, once."""
        command = self.plan.segments[index].gripper_command_at_end
        if index in self._gripped or command.action == GripperAction.NONE:
            return []
        self._gripped.add(index)
        return self._grip(command, now_s, execute_at_s)

    def _grip(self, command: GripperCommand, now_s: float,
              execute_at_s: float = 0.0) -> list[Command]:
        """The command for ``execute_at_s``; one for a time not in the future goes at once."""
        timed = execute_at_s > now_s
        self._timed_sent = self._timed_sent or timed
        step = CommandGripper(command, execute_at_s if timed else 0.0)
        self._grips_pending.append((step, now_s))
        return [step]

    def _stop(self, outcome: Outcome, message: str) -> list[Command]:
        if self.done:
            return []
        commands: list[Command] = []
        if self._sent > 0:
            names = self.plan.segments[0].trajectory.joint_names
            hold = None
            if self._state is not None:
                measured = self._state.position_of()
                if all(n in measured for n in names):
                    hold = tuple(measured[n] for n in names)
            commands.append(StopMotion(names, hold, message))
        if self._timed_sent:  # the commands queued for this plan's later boundaries are void
            commands.append(CommandGripper(GripperCommand(), clear_queued=True))
        return commands + self._finish(outcome, message)

    def _finish(self, outcome: Outcome, message: str) -> list[Command]:
        self.phase = Phase.DONE
        self.outcome = outcome
        self.message = message
        return [Finished(outcome, message)]
