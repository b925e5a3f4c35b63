"""A plan queued behind the running one: the hand-over in the machine, and the queue's rules."""

from __future__ import annotations

import dataclasses

import pytest

from raapwaste_executor.config import ExecutorConfig
from raapwaste_executor.machine import CommandGripper, Finished, Phase, PlanExecution, SendSegment
from raapwaste_executor.plan_queue import Begin, PlanQueue, Void
from raapwaste_executor.records import GripperReply, Outcome
from raapwaste_robots.plans import Plan
from tests.raapwaste_executor.plans import GRASP, RELEASE, segment, state

CONFIG = ExecutorConfig()
LEAD_S = CONFIG.segment_send_lead_s


def stamped(plan: Plan) -> Plan:
    """Each trajectory stamped with its absolute start, as the scheduler's are."""
    return dataclasses.replace(plan, segments=tuple(
        dataclasses.replace(s, trajectory=dataclasses.replace(
            s.trajectory, start_time_s=plan.start_time_s + s.t_offset_s))
        for s in plan.segments))


def pick(object_id: int, start_s: float, q0: float) -> Plan:
    """Approach q0 -> q0 + 0.5 in 1 s and grasp; retreat to q0 + 0.2 in 1 s and release."""
    return stamped(Plan(object_id, start_s, (
        segment('approach', 0.0, q0, q0 + 0.5, command=GRASP),
        segment('retreat', 1.0, q0 + 0.5, q0 + 0.2, command=RELEASE))))


def running_to_its_last_segment() -> PlanExecution:
    """Plan 1 (10 s to 12 s), both segments with the controller, the second accepted."""
    first = PlanExecution(pick(1, 10.0, 0.0), CONFIG, verify_held=True)
    first.begin(9.0, state(0.0))
    assert first.tick(10.0 - LEAD_S) == [SendSegment(0)]
    first.on_controller_accepted(0, 9.6)
    assert not first.ready_for_successor
    assert first.tick(11.0 - LEAD_S) == [SendSegment(1), CommandGripper(GRASP, 11.0)]
    first.on_gripper_result(GripperReply(True, queued=True), 10.55)
    first.on_controller_accepted(1, 10.6)
    return first


def test_a_stamped_last_segment_releases_at_its_end_timed_ahead() -> None:
    first = running_to_its_last_segment()
    # The release goes out the lead before the plan's end, for that time: it does not wait
    # for the controller's result (in the graph a round trip later).
    assert first.tick(12.0 - LEAD_S) == [CommandGripper(RELEASE, 12.0)]


def test_the_successor_begins_from_the_last_point_and_takes_over_at_the_end() -> None:
    first = running_to_its_last_segment()
    assert first.ready_for_successor and first.end_time_s == pytest.approx(12.0)
    assert first.final_state().positions == pytest.approx((0.2, 0.2))
    second = PlanExecution(pick(2, 12.15, 0.2), CONFIG, verify_held=True)
    first.hand_over()
    assert second.begin(11.2, first.final_state(), after_predecessor=True) == []
    assert second.phase is Phase.WAITING
    # The arm is still on plan 1: plan 2 does not judge it before its start.
    assert second.on_joint_state(state(0.45, stamp_s=11.3), 11.3) == []
    assert second.tick(12.15 - LEAD_S) == [SendSegment(0)]
    # The controller preempts plan 1's last goal with plan 2's first: not a failure.
    assert first.on_controller_result(1, False, 'preempted', 11.66) == []
    first.on_joint_state(state(0.22, stamp_s=11.95), 11.95)
    assert first.tick(12.0 - LEAD_S) == [CommandGripper(RELEASE, 12.0)]
    assert first.on_gripper_result(GripperReply(True, queued=True), 11.52) == []
    assert first.tick(12.0) == [] and first.phase is Phase.VERIFYING
    # From its end on the arm follows plan 2: plan 1 no longer holds it to its last point.
    assert first.on_joint_state(state(0.5, stamp_s=12.5), 12.5) == []
    assert first.on_gripper_state(False, 12.01) == [
        Finished(Outcome.SUCCEEDED, '2 segments executed')]
    assert first.segments_completed == 2 and not first.object_held


def test_a_successor_checked_against_the_wrong_end_is_a_mismatch() -> None:
    first = running_to_its_last_segment()
    second = PlanExecution(pick(2, 12.15, 0.0), CONFIG)
    commands = second.begin(11.2, first.final_state(), after_predecessor=True)
    assert commands[-1].outcome is Outcome.START_STATE_MISMATCH


class Item:
    """An adapter's record of one goal."""

    def __init__(self, plan: Plan) -> None:
        self.execution = PlanExecution(plan, CONFIG)


def queue(depth: int = 1) -> PlanQueue[Item]:
    return PlanQueue(lambda item: item.execution, depth)


def test_the_queue_begins_the_first_at_once_and_the_next_when_all_its_segments_are_out() -> None:
    plans = queue()
    first, second = Item(pick(1, 10.0, 0.0)), Item(pick(2, 12.15, 0.2))
    assert plans.offer(first) and plans.room() == 1
    assert plans.step() == Begin(first)
    first.execution.begin(9.0, state(0.0))
    assert plans.offer(second) and plans.room() == 0
    assert not plans.offer(Item(pick(3, 20.0, 0.2))), 'one running, one waiting'
    assert plans.step() is None
    first.execution.tick(9.5)
    first.execution.on_controller_accepted(0, 9.6)
    first.execution.tick(10.5)
    first.execution.on_controller_accepted(1, 10.6)
    step = plans.step()
    assert isinstance(step, Begin) and step.item is second
    assert step.before is first.execution
    assert step.before.final_state().positions == pytest.approx((0.2, 0.2))
    second.execution.begin(10.7, step.before.final_state(), after_predecessor=True)
    assert plans.active() == [first, second] and plans.step() is None


def test_the_queued_plan_is_void_when_the_one_before_fails() -> None:
    plans = queue()
    first, second = Item(pick(1, 10.0, 0.0)), Item(pick(2, 12.15, 0.2))
    plans.offer(first)
    first.execution.begin(9.0, state(0.0))
    plans.offer(second)
    first.execution.cancel()
    assert plans.step() == Void(second, 'the plan before it ended CANCELLED')
    second.execution.cancel('the plan before it ended CANCELLED')
    assert plans.step() is None
    # The ended ones leave when the next goal comes: it runs at once.
    third = Item(pick(3, 20.0, 0.0))
    assert plans.offer(third) and plans.step() == Begin(third)


def test_a_plan_voided_by_a_protective_stop_reports_the_stop_not_a_cancel() -> None:
    plans = queue()
    first, second = Item(pick(1, 10.0, 0.0)), Item(pick(2, 12.15, 0.2))
    plans.offer(first)
    plans.advance(9.0, state(0.0), lambda item, commands: None)
    plans.offer(second)
    first.execution.protective_stop('/raapwaste/protective_stop topic')
    assert plans.step() == Void(second, 'the plan before it ended PROTECTIVELY_STOPPED', True)
    plans.advance(9.5, state(0.0), lambda item, commands: None)
    assert second.execution.outcome is Outcome.PROTECTIVELY_STOPPED, second.execution.message


def test_after_an_unstamped_last_segment_the_next_begins_once_the_first_succeeded() -> None:
    plans = queue()
    home = Item(Plan(0, 10.0, (segment('home', 0.0, 0.0, 0.2),)))
    second = Item(pick(2, 12.0, 0.2))
    plans.offer(home)
    home.execution.begin(9.0, state(0.0))
    plans.offer(second)
    home.execution.tick(10.0)
    home.execution.on_controller_accepted(0, 10.05)
    assert plans.step() is None, 'its end is known only from its result'
    home.execution.on_controller_result(0, True, '', 11.0)
    assert home.execution.done and plans.step() == Begin(second)


def test_goals_not_yet_begun_run_in_the_order_of_their_start_times() -> None:
    plans = queue()
    late, early = Item(pick(2, 14.0, 0.2)), Item(pick(1, 10.0, 0.0))
    plans.offer(late)
    plans.offer(early)
    assert plans.items == [early, late]


def test_depth_zero_takes_one_goal_at_a_time() -> None:
    plans = queue(depth=0)
    assert plans.offer(Item(pick(1, 10.0, 0.0)))
    assert not plans.offer(Item(pick(2, 12.0, 0.2)))
    with pytest.raises(ValueError, match='depth'):
        queue(depth=2)


def test_advance_carries_the_decisions_out_and_refuses_while_latched() -> None:
    plans = queue()
    ran: list[tuple[int, list[object]]] = []

    def run(item: Item, commands: list[object]) -> None:
        ran.append((item.execution.plan.object_id, commands))

    first, second = Item(pick(1, 10.0, 0.0)), Item(pick(2, 12.15, 0.2))
    plans.offer(first)
    plans.advance(9.0, state(0.0), run)
    assert plans.begun(first) and first.execution.phase is Phase.WAITING
    plans.offer(second)
    for now_s in (9.5, 10.5):
        first.execution.tick(now_s)
        first.execution.on_controller_accepted(int(now_s > 10.0), now_s + 0.1)
    plans.advance(10.7, None, run)
    assert plans.begun(second) and second.execution.phase is Phase.WAITING
    assert first.execution.on_controller_result(1, False, 'preempted', 11.7) == [], \
        'handed over: the preemption is no failure'
    latched = Item(pick(3, 20.0, 0.0))
    first.execution.cancel()
    second.execution.cancel()
    plans.offer(latched)
    plans.advance(15.0, state(0.0), run, refuse_reason='latched (test); reset first')
    assert latched.execution.outcome is Outcome.PROTECTIVELY_STOPPED
    assert plans.items == []
