"""The executor's state machine, event by event, without ROS."""

from __future__ import annotations

import dataclasses
import math

import pytest

from raapwaste_executor.config import ExecutorConfig
from raapwaste_executor.machine import (
    CommandGripper,
    Finished,
    Phase,
    PlanExecution,
    SendSegment,
    StopMotion,
)
from raapwaste_executor.records import GripperReply, Outcome
from raapwaste_executor.stop import ProtectiveStopLatch
from raapwaste_robots.plans import GripperAction, GripperCommand, Plan, TrajectoryPoint
from tests.raapwaste_executor.plans import GRASP, JOINTS, segment, state, two_segment_plan

CONFIG = ExecutorConfig()


def started(plan: Plan | None = None, now_s: float = 9.0) -> PlanExecution:
    execution = PlanExecution(plan or two_segment_plan(), CONFIG)
    assert execution.begin(now_s, state(0.0)) == []
    return execution


def moving_first_segment() -> PlanExecution:
    execution = started()
    assert execution.tick(10.0) == [SendSegment(0)]
    return execution


def test_a_plan_runs_segment_gripper_segment_and_succeeds() -> None:
    execution = started()
    assert execution.phase is Phase.WAITING
    assert execution.tick(9.99) == []
    assert execution.feedback().segment == 'waiting'
    assert execution.tick(10.0) == [SendSegment(0)]
    assert execution.on_joint_state(state(0.25), 10.5) == []
    # The grasp goes out with the next segment: the timeline does not wait for the answer.
    assert execution.on_controller_result(0, True, '', 11.0) == \
        [CommandGripper(GRASP), SendSegment(1)]
    assert execution.on_gripper_result(GripperReply(True, object_held=True), 11.01) == []
    assert execution.on_controller_result(1, True, '', 12.0) == \
        [Finished(Outcome.SUCCEEDED, '2 segments executed')]
    assert execution.object_held and execution.segments_completed == 2


def test_the_plan_ends_only_when_the_last_gripper_answer_is_in() -> None:
    execution = moving_first_segment()
    execution.on_controller_result(0, True, '', 11.0)
    assert execution.on_controller_result(1, True, '', 11.005) == []
    assert execution.on_gripper_result(GripperReply(True, object_held=True), 11.01) == \
        [Finished(Outcome.SUCCEEDED, '2 segments executed')]


def test_held_is_verified_by_a_gripper_state_stamped_after_the_end() -> None:
    # The answer to a release is the state right after the command: still held while the
    # cup vents. Only a state measured after the plan's end tells.
    execution = PlanExecution(two_segment_plan(), CONFIG, verify_held=True)
    execution.begin(9.0, state(0.0))
    execution.tick(10.0)
    execution.on_controller_result(0, True, '', 11.0)
    execution.on_gripper_result(GripperReply(True, object_held=True), 11.01)
    assert execution.on_controller_result(1, True, '', 12.0) == []
    assert execution.phase is Phase.VERIFYING
    assert execution.on_gripper_state(True, 11.99) == []  # measured before the end
    assert execution.on_gripper_state(False, 12.0) == \
        [Finished(Outcome.SUCCEEDED, '2 segments executed')]
    assert not execution.object_held


def test_without_a_later_gripper_state_the_last_answer_stands() -> None:
    execution = PlanExecution(two_segment_plan(), CONFIG, verify_held=True)
    execution.begin(9.0, state(0.0))
    execution.tick(10.0)
    execution.on_controller_result(0, True, '', 11.0)
    execution.on_gripper_result(GripperReply(True, object_held=True), 11.01)
    execution.on_controller_result(1, True, '', 12.0)
    assert execution.tick(12.0 + CONFIG.gripper_timeout_s) == []
    commands = execution.tick(12.0 + CONFIG.gripper_timeout_s + 0.01)
    assert commands[-1].outcome is Outcome.SUCCEEDED and execution.object_held
    assert 'no gripper state' in commands[-1].message


def test_tracking_compares_with_the_desired_state_at_the_measurement_stamp() -> None:
    execution = moving_first_segment()
    # Measured at 10.5 s (0.25 rad on the path), received 0.3 s later: no error.
    execution.on_joint_state(state(0.25, stamp_s=10.5), 10.8)
    assert execution.feedback().tracking_error_rad == pytest.approx(0.0, abs=1e-9)


def test_next_segment_waits_for_its_t_offset() -> None:
    execution = moving_first_segment()
    assert execution.on_controller_result(0, True, '', 10.6) == [CommandGripper(GRASP)]
    assert execution.on_gripper_result(GripperReply(True), 10.7) == []
    assert execution.tick(10.99) == []
    assert execution.tick(11.0) == [SendSegment(1)]


@pytest.mark.parametrize('now_s, outcome', [
    (10.001, Outcome.LATE),
    (10.0, None),
    (9.0, None),
])
def test_a_plan_whose_start_time_passed_is_late(now_s: float, outcome: Outcome | None) -> None:
    execution = PlanExecution(two_segment_plan(), CONFIG)
    commands = execution.begin(now_s, state(0.0))
    assert (commands[-1].outcome if commands and isinstance(commands[-1], Finished)
            else None) is outcome


@pytest.mark.parametrize('measured_rad, names, outcome', [
    (0.009, JOINTS, None),
    (0.011, JOINTS, Outcome.START_STATE_MISMATCH),
    (-0.02, JOINTS, Outcome.START_STATE_MISMATCH),
    (0.0, ('j1',), Outcome.START_STATE_MISMATCH),
    (0.0, ('j2', 'j1', 'j3'), None),
])
def test_first_point_beyond_start_tolerance_is_a_mismatch(
        measured_rad: float, names: tuple[str, ...], outcome: Outcome | None) -> None:
    execution = PlanExecution(two_segment_plan(), CONFIG)
    commands = execution.begin(5.0, state(measured_rad, names=names))
    assert (commands[0].outcome if commands else None) is outcome


def test_no_joint_state_is_a_mismatch() -> None:
    commands = PlanExecution(two_segment_plan(), CONFIG).begin(5.0, None)
    assert commands == [Finished(Outcome.START_STATE_MISMATCH, 'no joint state received yet')]


def _with_points(*points: TrajectoryPoint) -> Plan:
    plan = two_segment_plan()
    first = plan.segments[0]
    bad = dataclasses.replace(first, trajectory=dataclasses.replace(first.trajectory,
                                                                    points=points))
    return dataclasses.replace(plan, segments=(bad,) + plan.segments[1:])


@pytest.mark.parametrize('plan, words', [
    (dataclasses.replace(two_segment_plan(), segments=()), 'no segments'),
    (_with_points(), 'no points'),
    (_with_points(TrajectoryPoint(0.0, (0.0,))), '1 positions for 2 joints'),
    (_with_points(TrajectoryPoint(0.0, (0.0, math.nan))), 'non-finite'),
    (_with_points(TrajectoryPoint(1.0, (0.0, 0.0)), TrajectoryPoint(1.0, (0.0, 0.0))),
     'strictly increase'),
    (dataclasses.replace(two_segment_plan(), start_time_s=math.inf), 'not finite'),
    (dataclasses.replace(two_segment_plan(), segments=(
        segment('a', 1.0, 0.0, 0.1), segment('b', 0.5, 0.1, 0.2))), 't_offset'),
])
def test_malformed_plans_are_invalid_with_a_reason(plan: Plan, words: str) -> None:
    commands = PlanExecution(plan, CONFIG).begin(0.0, state(0.0))
    assert len(commands) == 1 and commands[0].outcome is Outcome.INVALID_PLAN
    assert words in commands[0].message


def test_segment_past_scaled_duration_plus_margin_times_out_and_stops() -> None:
    execution = moving_first_segment()
    execution.on_joint_state(state(0.5), 11.0)
    assert execution.tick(10.0 + 1.1 * 1.0 + 0.5) == []  # exactly at the limit: still fine
    commands = execution.tick(10.0 + 1.1 * 1.0 + 0.5 + 0.01)
    assert isinstance(commands[0], StopMotion) and commands[0].hold_positions == (0.5, 0.5)
    assert commands[1].outcome is Outcome.TIMED_OUT


def test_tracking_error_beyond_threshold_aborts_on_disturbance_and_holds() -> None:
    execution = moving_first_segment()
    assert execution.on_joint_state(state(0.25 + 0.19), 10.5) == []  # within 0.2 rad
    commands = execution.on_joint_state(state(0.25 + 0.3), 10.5)
    assert commands[0] == StopMotion(JOINTS, (0.55, 0.55), commands[1].message)
    assert commands[1].outcome is Outcome.ABORTED_ON_DISTURBANCE
    assert 'tracking error' in commands[1].message


def test_segment_time_counts_from_the_controller_accepting_it() -> None:
    execution = moving_first_segment()
    execution.on_controller_accepted(0, 10.4)  # the goal took 0.4 s to be accepted
    assert execution.tick(10.4 + 1.6) == []
    assert execution.tick(10.4 + 1.61)[-1].outcome is Outcome.TIMED_OUT


def test_the_result_latency_the_node_measures_extends_the_deadline() -> None:
    execution = moving_first_segment()
    execution.result_latency_s = 0.45  # 0.15 s wall at a real-time factor of 3
    assert execution.tick(10.0 + 1.6 + 0.45) == []
    commands = execution.tick(10.0 + 1.6 + 0.46)
    assert commands[-1].outcome is Outcome.TIMED_OUT and '0.450 s latency' in commands[-1].message


def test_a_robot_slightly_behind_in_time_is_not_disturbed() -> None:
    execution = moving_first_segment()
    # 0.5 rad/s: 40 ms behind is 0.02 rad, absorbed by the 50 ms slack window.
    execution.on_joint_state(state(0.25 - 0.02), 10.5)
    assert execution.feedback().tracking_error_rad == pytest.approx(0.0, abs=1e-9)


def test_controller_failure_ends_controller_failed() -> None:
    execution = moving_first_segment()
    commands = execution.on_controller_result(0, False, 'PATH_TOLERANCE_VIOLATED', 10.5)
    assert commands[-1].outcome is Outcome.CONTROLLER_FAILED
    assert 'PATH_TOLERANCE_VIOLATED' in commands[-1].message


def test_stale_controller_answers_are_ignored() -> None:
    execution = moving_first_segment()
    assert execution.on_controller_result(3, True, '', 10.5) == []
    execution.cancel()
    assert execution.on_controller_result(0, False, 'cancelled', 10.6) == []
    assert execution.outcome is Outcome.CANCELLED


@pytest.mark.parametrize('event', ['refused', 'silent'])
def test_gripper_failure_ends_gripper_failed(event: str) -> None:
    execution = moving_first_segment()
    execution.on_controller_result(0, True, '', 11.0)
    if event == 'refused':
        commands = execution.on_gripper_result(GripperReply(False, message='no air'), 11.1)
    else:
        commands = execution.tick(11.0 + CONFIG.gripper_timeout_s + 0.01)
    assert commands[-1].outcome is Outcome.GRIPPER_FAILED


def test_cancel_while_moving_stops_and_ends_cancelled() -> None:
    execution = moving_first_segment()
    execution.on_joint_state(state(0.1), 10.2)
    commands = execution.cancel()
    assert isinstance(commands[0], StopMotion) and commands[1].outcome is Outcome.CANCELLED
    assert execution.cancel() == []  # idempotent


def test_cancel_while_waiting_needs_no_stop() -> None:
    execution = started()
    assert execution.cancel() == [Finished(Outcome.CANCELLED, 'cancelled by the client')]


def test_protective_stop_ends_the_execution_stopped() -> None:
    execution = moving_first_segment()
    commands = execution.protective_stop('topic')
    assert isinstance(commands[0], StopMotion)
    assert commands[1].outcome is Outcome.PROTECTIVELY_STOPPED


def test_protective_stop_latches_until_reset() -> None:
    latch = ProtectiveStopLatch()
    assert latch.trigger('button', 1.0) and latch.latched
    assert not latch.trigger('again', 2.0)
    assert latch.reason == 'button' and latch.since_s == 1.0
    assert latch.reset() and not latch.latched
    assert not latch.reset()
    assert (latch.stops, latch.resets) == (1, 1)


def test_config_refuses_out_of_range_values_naming_them() -> None:
    with pytest.raises(ValueError, match='disturbance_threshold_rad'):
        ExecutorConfig.from_values({'disturbance_threshold_rad': -1.0})
    assert ExecutorConfig.from_values({'timeout_margin_s': 1}).timeout_margin_s == 1.0
    assert CONFIG.segment_deadline_s(2.0) == pytest.approx(2.7)


def stamped_plan(start_time_s: float = 10.0) -> Plan:
    """two_segment_plan with each trajectory stamped with its absolute start (the scheduler's)."""
    plan = two_segment_plan(start_time_s)
    return dataclasses.replace(plan, segments=tuple(
        dataclasses.replace(s, trajectory=dataclasses.replace(
            s.trajectory, start_time_s=start_time_s + s.t_offset_s)) for s in plan.segments))


LEAD_S = CONFIG.segment_send_lead_s


def test_a_stamped_first_segment_goes_out_its_lead_ahead_and_waits_for_its_stamp() -> None:
    execution = PlanExecution(stamped_plan(), CONFIG)
    assert execution.begin(9.0, state(0.0)) == []
    assert execution.tick(10.0 - LEAD_S - 0.01) == []
    assert execution.tick(10.0 - LEAD_S) == [SendSegment(0)]
    assert execution.feedback().segment == 'waiting'  # the plan starts at 10 s
    # Before the stamp the robot must still stand at the first point.
    execution.on_joint_state(state(0.0, stamp_s=9.9), 9.9)
    assert execution.feedback().tracking_error_rad == pytest.approx(0.0, abs=1e-9)


def sent_ahead() -> PlanExecution:
    """The stamped plan with the first segment accepted and the second just sent ahead."""
    execution = PlanExecution(stamped_plan(), CONFIG)
    execution.begin(9.0, state(0.0))
    execution.tick(10.0 - LEAD_S)
    assert execution.on_controller_accepted(0, 10.0 - LEAD_S + 0.05) == []
    assert execution.tick(11.0 - LEAD_S - 0.01) == []
    # Without the first segment's result; its gripper command goes out with the goal that
    # starts at its end, for that time (11 s): the sim applies it then.
    assert execution.tick(11.0 - LEAD_S) == [SendSegment(1), CommandGripper(GRASP, 11.0)]
    return execution


def test_a_stamped_segment_goes_out_its_lead_ahead_while_the_previous_one_runs() -> None:
    execution = sent_ahead()
    assert execution.feedback().segment == 'approach'  # the timeline is still in it
    # The controller preempts the first goal at once (it keeps following it to its end): that
    # answer is ignored, and a state measured before the second stamp is compared with the
    # first segment (0.8 s into 0 -> 0.5 rad in 1 s).
    assert execution.on_controller_result(0, False, 'preempted', 11.0 - LEAD_S + 0.02) == []
    assert execution.on_controller_accepted(1, 11.0 - LEAD_S + 0.05) == []
    execution.on_joint_state(state(0.4, stamp_s=10.8), 10.81)
    assert execution.feedback().tracking_error_rad == pytest.approx(0.0, abs=1e-9)
    assert execution.on_gripper_result(GripperReply(True, queued=True), 10.6) == []
    assert execution.tick(10.99) == []
    assert execution.tick(11.0) == []  # the boundary: the sim applies the queued grasp
    assert execution.feedback().segment == 'retreat' and execution.segments_completed == 1
    assert execution.on_controller_result(1, True, '', 12.0) == \
        [Finished(Outcome.SUCCEEDED, '2 segments executed')]


def test_a_segment_sent_ahead_waits_for_the_previous_one_to_be_accepted() -> None:
    execution = PlanExecution(stamped_plan(), CONFIG)
    execution.begin(9.0, state(0.0))
    execution.tick(10.0 - LEAD_S)
    # One goal in flight at a time; the gripper's timeline does not wait for the goal.
    assert execution.tick(11.0 - LEAD_S) == [CommandGripper(GRASP, 11.0)]
    assert execution.on_controller_accepted(0, 11.0 - LEAD_S + 0.01) == [SendSegment(1)]


def test_a_segment_sent_ahead_times_out_counting_from_its_stamp() -> None:
    execution = sent_ahead()
    execution.on_controller_accepted(1, 11.0 - LEAD_S + 0.05)
    execution.on_gripper_result(GripperReply(True, queued=True), 11.0 - LEAD_S + 0.06)
    execution.tick(11.0)
    execution.on_joint_state(state(0.2), 12.0)
    assert execution.tick(11.0 + 1.1 * 1.0 + 0.5) == []
    assert execution.tick(11.0 + 1.1 * 1.0 + 0.51)[-1].outcome is Outcome.TIMED_OUT


def test_a_push_while_a_segment_waits_for_its_stamp_aborts_on_disturbance() -> None:
    execution = sent_ahead()
    commands = execution.on_joint_state(state(0.4 + 0.3, stamp_s=10.8), 10.81)
    assert commands[0] == StopMotion(JOINTS, (0.7, 0.7), commands[-1].message)
    assert commands[-1].outcome is Outcome.ABORTED_ON_DISTURBANCE
    assert "segment 0 ('approach', 0.800 s of 1.000 s)" in commands[-1].message


def test_without_a_lead_a_stamped_segment_goes_out_at_its_stamp_with_the_gripper() -> None:
    execution = PlanExecution(stamped_plan(), dataclasses.replace(CONFIG,
                                                                  segment_send_lead_s=0.0))
    execution.begin(9.0, state(0.0))
    assert execution.tick(10.0) == [SendSegment(0)]
    execution.on_controller_accepted(0, 10.02)
    # The gripper command at its time, at once (execute_at 0): as without timing.
    assert execution.tick(11.0) == [SendSegment(1), CommandGripper(GRASP)]
    # The first segment's late result only counts.
    assert execution.on_controller_result(0, True, '', 11.02) == []
    execution.on_gripper_result(GripperReply(True, object_held=True), 11.03)
    assert execution.on_controller_result(1, True, '', 12.0) == \
        [Finished(Outcome.SUCCEEDED, '2 segments executed')]
    assert execution.segments_completed == 2


# --- gripper commands timed on the controller's clock ---------------------------------------

PREPARE = GripperCommand(GripperAction.PREPARE, opening_m=0.08)
CLEAR = CommandGripper(GripperCommand(), clear_queued=True)


def test_the_grasp_goes_out_the_lead_ahead_carrying_the_boundary_time() -> None:
    execution = PlanExecution(stamped_plan(), CONFIG)
    execution.begin(9.0, state(0.0))
    execution.tick(10.0 - LEAD_S)
    execution.on_controller_accepted(0, 10.0 - LEAD_S + 0.05)
    assert execution.tick(11.0 - LEAD_S - 0.01) == []
    # Just after the goal that starts at the boundary (11 s), for the boundary.
    assert execution.tick(11.0 - LEAD_S) == [SendSegment(1),
                                              CommandGripper(GRASP, execute_at_s=11.0)]
    assert execution.tick(11.0) == []  # issued once
    assert execution.on_controller_result(0, True, '', 11.0) == []


def test_the_initial_command_goes_out_the_lead_before_the_start_for_the_start() -> None:
    plan = dataclasses.replace(stamped_plan(), initial_gripper_command=PREPARE)
    execution = PlanExecution(plan, CONFIG)
    assert execution.begin(9.0, state(0.0)) == []
    assert execution.tick(10.0 - LEAD_S) == [CommandGripper(PREPARE, 10.0), SendSegment(0)]


def test_a_queued_grasps_answer_is_no_evidence_of_holding() -> None:
    execution = PlanExecution(stamped_plan(), CONFIG, verify_held=True)
    execution.begin(9.0, state(0.0))
    execution.tick(10.0 - LEAD_S)
    execution.on_controller_accepted(0, 10.0 - LEAD_S + 0.05)
    execution.tick(11.0 - LEAD_S)
    # The answer is the state before the grasp was applied: says nothing.
    execution.on_gripper_result(GripperReply(True, object_held=False, queued=True), 10.6)
    execution.on_controller_accepted(1, 10.6)
    assert execution.on_controller_result(1, True, '', 12.0) == []
    assert execution.phase is Phase.VERIFYING
    assert execution.on_gripper_state(True, 12.0) == \
        [Finished(Outcome.SUCCEEDED, '2 segments executed')]
    assert execution.object_held


def test_answers_to_several_outstanding_commands_match_what_was_sent() -> None:
    plan = dataclasses.replace(stamped_plan(), initial_gripper_command=PREPARE)
    execution = PlanExecution(plan, CONFIG)
    execution.begin(9.0, state(0.0))
    execution.tick(10.0 - LEAD_S)  # the initial command goes out
    execution.on_controller_accepted(0, 10.0 - LEAD_S + 0.01)
    execution.tick(11.0 - LEAD_S)  # the grasp goes out
    # The grasp's answer comes first: the initial command's is still awaited.
    assert execution.on_gripper_result(GripperReply(True, queued=True), 10.6,
                                       CommandGripper(GRASP, 11.0)) == []
    commands = execution.tick(10.0 - LEAD_S + CONFIG.gripper_timeout_s + 0.01)
    assert commands[-1].outcome is Outcome.GRIPPER_FAILED and 'PREPARE' in commands[-1].message


def test_each_gripper_answer_is_awaited_from_its_own_sending() -> None:
    execution = sent_ahead()  # the grasp went out at 11 s - lead
    limit_s = 11.0 - LEAD_S + CONFIG.gripper_timeout_s
    execution.on_controller_accepted(1, 11.0 - LEAD_S + 0.05)
    execution.on_joint_state(state(0.5), 11.0)
    assert not any(isinstance(c, Finished) for c in execution.tick(limit_s))
    commands = execution.tick(limit_s + 0.01)
    assert commands[-1].outcome is Outcome.GRIPPER_FAILED and 'GRASP' in commands[-1].message
    assert CLEAR in commands  # a stop voids what the plan queued


@pytest.mark.parametrize('stop', ['cancel', 'protective_stop', 'disturbance'])
def test_a_stop_clears_the_queued_gripper_commands(stop: str) -> None:
    execution = sent_ahead()  # the grasp is queued for 11 s
    if stop == 'cancel':
        commands = execution.cancel()
    elif stop == 'protective_stop':
        commands = execution.protective_stop('button')
    else:
        commands = execution.on_joint_state(state(0.4 + 0.3, stamp_s=10.8), 10.81)
    assert isinstance(commands[0], StopMotion) and commands[1] == CLEAR
    assert isinstance(commands[2], Finished) and len(commands) == 3
    assert commands[1].command.action is GripperAction.NONE and commands[1].execute_at_s == 0.0
    assert commands[1].clear_queued


def test_a_stop_before_any_timed_command_sends_no_clear() -> None:
    execution = PlanExecution(stamped_plan(), dataclasses.replace(CONFIG,
                                                                  segment_send_lead_s=0.0))
    execution.begin(9.0, state(0.0))
    execution.tick(10.0)
    assert CLEAR not in execution.cancel()
