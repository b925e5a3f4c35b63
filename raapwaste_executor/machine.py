"""The execution of one plan as a state machine, driven by events from the node.

The node feeds events — the clock (:meth:`PlanExecution.tick`), joint states, controller and
gripper answers, cancel and protective stop — and carries out the returned commands:
:class:`SendSegment` (forward segment ``index`` of the original message, unchanged),
:class:`CommandGripper`, :class:`StopMotion` (cancel the controller goal and hold) and, last,
:class:`Finished`. Nothing here blocks or reads a clock, so every path is a plain unit test.

Phases: WAITING for the start time → MOVING a segment → the next segment, each sent no
earlier than start + its t_offset → (VERIFYING) → DONE.

When the next segment goes out: a segment whose trajectory carries its absolute start time
(``header.stamp``; the controller starts it there, as joint_trajectory_controller does) is on
the plan's timeline, so it is sent when the clock reaches that time, without waiting for the
previous segment's result: the result's round trip would leave the tool standing still while
the object rides on (the previous segment has ended by then; its late result is only counted).
The first segment, with nothing before it to cut short, goes out ``send_ahead_s`` early and
waits in the controller for its stamp. Segments without a stamp start on receipt, so each is
sent once the previous one's result is in. A segment's gripper command is issued at its end
(its result, or its nominal end on the timeline) together with the next segment: motion does
not wait for the gripper's answer (the retreat opens with the hold at belt speed while the
gripper closes). The answer is awaited in the background, within ``gripper_timeout_s``; a
refusal or silence is GRIPPER_FAILED. A segment past
``scaling × expected + margin`` is TIMED_OUT; a tracking error beyond the threshold is
ABORTED_ON_DISTURBANCE; both stop the robot at once.

Whether the object is still held at the end: a gripper's answer to a command is its state right
after the command, before it has actuated (a vented cup still holds for its release time). With
``verify_held`` the execution therefore ends in VERIFYING until a gripper state (fed with
:meth:`PlanExecution.on_gripper_state`) stamped at or after the last segment's end says what is
held; without one within ``gripper_timeout_s`` the last answer stands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from raapwaste_executor.config import ExecutorConfig
from raapwaste_executor.records import (
    GripperAction, GripperCommand, GripperReply, JointStateSample, Outcome, Plan, Trajectory)
from raapwaste_executor.tracking import tracking_error_rad
from raapwaste_executor.validation import check_plan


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
    """Send this command to the gripper."""

    command: GripperCommand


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
    """

    def __init__(self, plan: Plan, config: ExecutorConfig, verify_held: bool = False) -> None:
        self.plan = plan
        self.config = config
        self.verify_held = verify_held
        self.phase = Phase.NEW
        self.outcome: Outcome | None = None
        self.message = ''
        self.segments_completed = 0
        self.object_held = False
        self.max_tracking_error_rad = 0.0
        self._sent = 0  # segments sent to the controller; the last one sent is the current
        self._result_in = False  # the current segment's result arrived (successful)
        self._gripped: set[int] = set()  # segments whose end-of-segment command was issued
        self._segment_start_s = 0.0
        self._grip_pending: GripperCommand | None = None
        self._grip_start_s = 0.0
        self._verify_after_s = math.inf
        self._state: JointStateSample | None = None
        self._error_rad = 0.0
        self._now_s = -math.inf
        self._initial_sent = False
        self.time_slack_s = config.tracking_time_slack_s
        """Slack of the tracking comparison, s; the node widens it with the real-time factor."""

    @property
    def done(self) -> bool:
        return self.phase is Phase.DONE

    @property
    def segment_index(self) -> int:
        """The segment being executed (the last one sent), or the next to send."""
        return max(0, self._sent - 1) if self._running() else self._sent

    def feedback(self) -> Feedback:
        # 'waiting' only before the first segment: between two segments the plan is under way.
        waiting = self.phase is Phase.NEW or (self.phase is Phase.WAITING and self._sent == 0)
        index = self.segment_index
        name = 'waiting' if waiting else self.plan.segments[
            min(index, len(self.plan.segments) - 1)].name
        return Feedback(name, index, self._error_rad,
                        max(0.0, self.plan.start_time_s - self._now_s) if waiting else 0.0)

    # --- events -------------------------------------------------------------------------

    def begin(self, now_s: float, state: JointStateSample | None) -> list[Command]:
        """Check the plan against the clock and the measured state; start waiting."""
        self._now_s = now_s
        self._state = state
        refusal = check_plan(self.plan, now_s, state, self.config.start_tolerance_rad)
        if refusal is not None:
            return self._finish(*refusal)
        self.phase = Phase.WAITING
        return self._advance(now_s)

    def tick(self, now_s: float) -> list[Command]:
        """The clock moved: start when due, check deadlines."""
        self._now_s = max(self._now_s, now_s)
        if self._grip_pending is not None and \
                now_s - self._grip_start_s > self.config.gripper_timeout_s:
            return self._stop(Outcome.GRIPPER_FAILED, (
                f'gripper did not answer {self._grip_pending.action.name} within '
                f'{self.config.gripper_timeout_s} s'))
        if self._running():
            index = self._sent - 1
            expected_s = self.plan.segments[index].trajectory.duration_s
            limit_s = self.config.segment_deadline_s(expected_s)
            if now_s - self._segment_start_s > limit_s:
                return self._stop(Outcome.TIMED_OUT, (
                    f'segment {index} ({self.plan.segments[index].name!r}) ran '
                    f'{now_s - self._segment_start_s:.3f} s, allowed {limit_s:.3f} s '
                    f'({self.config.timeout_scaling} x {expected_s:.3f} s + '
                    f'{self.config.timeout_margin_s} s)'))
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
                f'({self.plan.segments[index].name!r}) exceeds '
                f'{self.config.disturbance_threshold_rad} rad'))
        return []

    def on_controller_accepted(self, index: int, now_s: float) -> list[Command]:
        """The controller accepted segment ``index``: its duration counts from its start (its
        stamp, or now for one that starts on receipt)."""
        if self._running() and index == self._sent - 1:
            stamp_s = self.plan.segments[index].trajectory.start_time_s
            self._segment_start_s = max(self._segment_start_s, now_s, stamp_s)
        return []

    def on_controller_result(self, index: int, success: bool, message: str,
                             now_s: float) -> list[Command]:
        """The controller finished (or rejected) segment ``index``."""
        if self.done or index >= self._sent:
            return []  # an answer for a goal we never sent, or the execution is over
        if index < self._sent - 1:
            # Superseded on the timeline: the next segment went out at this one's end. Its
            # late success counts; its failure is the preemption by that very next segment
            # (the tracking monitor watches the motion itself).
            if success:
                self.segments_completed += 1
            return []
        if self._result_in:
            return []
        if not success:
            return self._stop(Outcome.CONTROLLER_FAILED,
                              f'controller failed segment {index} '
                              f'({self.plan.segments[index].name!r}): {message}')
        self._result_in = True
        self.segments_completed += 1
        self.phase = Phase.WAITING
        return self._end_grip(index, now_s) + self._advance(now_s)

    def on_gripper_result(self, reply: GripperReply, now_s: float) -> list[Command]:
        """The gripper answered the outstanding command."""
        if self._grip_pending is None or self.done:
            return []
        command, self._grip_pending = self._grip_pending, None
        # The answer is the state right after the command, before the gripper has actuated:
        # after a grasp it is the best evidence there is until a later state; after an
        # acknowledged release it still reads "held" for the release time, so it is none.
        if command.action == GripperAction.GRASP:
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

    def _send_time_s(self, index: int) -> float:
        """When segment ``index`` may go out (the previous one's result may be needed too)."""
        due_s = self.plan.start_time_s + self.plan.segments[index].t_offset_s
        if index == 0 and self._stamped(0):
            return due_s - self.config.send_ahead_s
        return due_s

    def _advance(self, now_s: float) -> list[Command]:
        """Issue the initial gripper command at the start time and each segment when due."""
        if self.phase not in (Phase.WAITING, Phase.MOVING):
            return []
        commands: list[Command] = []
        if not self._initial_sent and now_s >= self.plan.start_time_s:
            self._initial_sent = True  # issued once, at the start time
            if self.plan.initial_gripper_command.action != GripperAction.NONE:
                commands += self._grip(self.plan.initial_gripper_command, now_s)
        n = len(self.plan.segments)
        if self._sent >= n:
            if self._result_in and self._grip_pending is None and self._initial_sent:
                if self.verify_held:
                    self.phase = Phase.VERIFYING
                    self._verify_after_s = now_s
                    return commands
                return commands + self._finish(Outcome.SUCCEEDED,
                                               f'{self.segments_completed} segments executed')
            return commands
        index = self._sent
        if now_s < self._send_time_s(index):
            return commands
        if index > 0 and not self._result_in and not self._stamped(index):
            return commands  # starts on receipt: only after the previous one has ended
        if index > 0:
            commands += self._end_grip(index - 1, now_s)
            if self.done:
                return commands
        self._sent += 1
        self._result_in = False
        self.phase = Phase.MOVING
        self._segment_start_s = max(now_s, self.plan.segments[index].trajectory.start_time_s)
        return commands + [SendSegment(index)]

    def _end_grip(self, index: int, now_s: float) -> list[Command]:
        """Segment ``index``'s gripper command, once."""
        command = self.plan.segments[index].gripper_command_at_end
        if index in self._gripped or command.action == GripperAction.NONE:
            return []
        self._gripped.add(index)
        return self._grip(command, now_s)

    def _grip(self, command: GripperCommand, now_s: float) -> list[Command]:
        if self._grip_pending is not None:
            # Segments are far longer than a gripper answer; a second command while one is
            # unanswered means the gripper hangs.
            return self._stop(Outcome.GRIPPER_FAILED, (
                f'gripper still silent on {self._grip_pending.action.name} when '
                f'{command.action.name} was due'))
        self._grip_pending = command
        self._grip_start_s = now_s
        return [CommandGripper(command)]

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
        return commands + self._finish(outcome, message)

    def _finish(self, outcome: Outcome, message: str) -> list[Command]:
        self.phase = Phase.DONE
        self.outcome = outcome
        self.message = message
        return [Finished(outcome, message)]
