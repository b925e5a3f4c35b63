"""The executor node across processes, against a fake controller and gripper (fake_cell)."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.ros_helpers import NodeProcess

pytestmark = pytest.mark.graph

TIMEOUT_S = 30.0
LEAD_S = 1.5
"""A plan starts this long after it is sent: on a loaded machine the goal takes a good part of
a second to reach the executor (one sent 0.5 s ahead arrived 0.23 s late)."""


def spin_until(node: Any, done: Callable[[], Any], timeout_s: float = TIMEOUT_S) -> bool:
    import rclpy

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not done():
        rclpy.spin_once(node, timeout_sec=0.02)
    return bool(done())


class Harness:
    """The test's side: an ExecutePlan client on sim time, and what the fake cell echoes."""

    def __init__(self, context: Any, processes: list[NodeProcess]) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.action import ActionClient
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from std_msgs.msg import Bool, Float64
        from std_srvs.srv import Trigger
        from trajectory_msgs.msg import JointTrajectory

        from raapwaste_msgs.action import ExecutePlan
        from tests.raapwaste_executor.fake_cell import LATCHED

        self.processes = processes
        self.node = Node('executor_test_client', context=context,
                         parameter_overrides=[Parameter('use_sim_time', value=True)])
        self.client = ActionClient(self.node, ExecutePlan, '/raapwaste/execute_plan')
        self.received: list[Any] = []
        self.node.create_subscription(JointTrajectory, '/fake/received', self.received.append,
                                      LATCHED)
        self.push = self.node.create_publisher(Float64, '/fake/push', 10)
        self.fail_next = self.node.create_publisher(Bool, '/fake/fail_next', 10)
        self.stop = self.node.create_client(Trigger, '/raapwaste/protective_stop')
        self.reset = self.node.create_client(Trigger, '/raapwaste/reset_protective_stop')
        # Ready: the action is there, the sim clock runs, the executor knows the joint state.
        self.ready = False
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)
        assert spin_until(self.node, lambda: self.client.server_is_ready() and
                          self.now_s() > 100.0 and self.ready), self.logs()

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            self.ready = self.ready or all(values.get(key) == 'True' for key in (
                'joint_state_received', 'controller_available', 'gripper_available'))

    def logs(self) -> str:
        return '\n'.join(f'--- {p.name}\n{p.output()}' for p in self.processes)

    def now_s(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def send(self, plan: Any, accepted: bool = True) -> Any:
        from raapwaste_msgs.action import ExecutePlan

        self.feedback: list[Any] = []
        future = self.client.send_goal_async(ExecutePlan.Goal(plan=plan),
                                             feedback_callback=self.feedback.append)
        assert spin_until(self.node, future.done), self.logs()
        handle = future.result()
        assert handle.accepted is accepted, self.logs()
        return handle

    def result(self, handle: Any) -> Any:
        future = handle.get_result_async()
        assert spin_until(self.node, future.done), self.logs()
        return future.result()

    def call(self, client: Any) -> Any:
        from std_srvs.srv import Trigger

        assert spin_until(self.node, client.service_is_ready), self.logs()
        future = client.call_async(Trigger.Request())
        assert spin_until(self.node, future.done), self.logs()
        return future.result()


def make_plan(start_s: float, durations_s: tuple[float, ...] = (0.5, 0.5), q0: float = 0.0,
              object_id: int = 3) -> Any:
    """A plan from q = ``q0``: each segment moves both joints by +0.1 rad, then grasp at the
    first."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from raapwaste_msgs.msg import GripperCommand, ManipulationPlan, PlanSegment
    from raapwaste_runtime.stamps import s_to_duration, s_to_time

    plan = ManipulationPlan(object_id=object_id, start_time=s_to_time(start_s))
    offset_s, q = 0.0, q0
    for i, duration_s in enumerate(durations_s):
        points = [JointTrajectoryPoint(positions=[q + 0.1 * k / 4] * 2,
                                       velocities=[0.0] * 2 if k in (0, 4) else [0.2] * 2,
                                       time_from_start=s_to_duration(duration_s * k / 4))
                  for k in range(5)]
        command = GripperCommand(action=GripperCommand.ACTION_GRASP if i == 0 else 0,
                                 pressure_pa=-6e4)
        plan.segments.append(PlanSegment(
            name='approach' if i == 0 else 'retreat', t_offset=s_to_duration(offset_s),
            trajectory=JointTrajectory(joint_names=['j1', 'j2'], points=points),
            gripper_command_at_end=command))
        offset_s += duration_s
        q += 0.1
    return plan


@pytest.fixture
def harness(ros_domain: int, rclpy_context: Any, tmp_path: Path) -> Iterator[Harness]:
    from tests.raapwaste_executor.fake_cell import COMMAND, EXECUTOR_COMMAND

    cell = NodeProcess(COMMAND, 'fake_cell', tmp_path)
    executor = NodeProcess(EXECUTOR_COMMAND, 'raapwaste_executor', tmp_path)
    try:
        test_harness = Harness(rclpy_context, [cell, executor])
        yield test_harness
        test_harness.node.destroy_node()
    finally:
        code = executor.stop()
        cell.stop()
    assert code == 0, f'exit code {code}\n' + executor.log_path.read_text()


def test_a_late_plan_is_refused_without_moving(harness: Harness) -> None:
    from raapwaste_msgs.action import ExecutePlan

    result = harness.result(harness.send(make_plan(harness.now_s() - 1.0))).result
    assert result.outcome == ExecutePlan.Result.LATE, result.message
    assert harness.received == []


def test_segments_are_forwarded_unchanged_and_the_plan_succeeds(harness: Harness) -> None:
    from raapwaste_msgs.action import ExecutePlan

    plan = make_plan(harness.now_s() + LEAD_S)
    result = harness.result(harness.send(plan)).result
    assert result.outcome == ExecutePlan.Result.SUCCEEDED, result.message + harness.logs()
    assert result.segments_completed == 2 and result.object_held
    assert spin_until(harness.node, lambda: len(harness.received) == 2)
    assert harness.received == [s.trajectory for s in plan.segments]
    assert any(f.feedback.segment == 'waiting' for f in harness.feedback)


def test_cancel_stops_the_robot_and_ends_cancelled(harness: Harness) -> None:
    from action_msgs.msg import GoalStatus

    from raapwaste_msgs.action import ExecutePlan

    handle = harness.send(make_plan(harness.now_s() + LEAD_S, durations_s=(20.0,)))
    assert spin_until(harness.node, lambda: harness.received), harness.logs()
    cancel = handle.cancel_goal_async()
    assert spin_until(harness.node, cancel.done)
    wrapped = harness.result(handle)
    assert wrapped.result.outcome == ExecutePlan.Result.CANCELLED, wrapped.result.message
    assert wrapped.status == GoalStatus.STATUS_CANCELED
    # After the segment, a one-point hold at the measured position.
    assert spin_until(harness.node, lambda: len(harness.received) == 2), harness.logs()
    assert len(harness.received[1].points) == 1


def test_a_push_aborts_on_disturbance(harness: Harness) -> None:
    from std_msgs.msg import Float64

    from raapwaste_msgs.action import ExecutePlan

    handle = harness.send(make_plan(harness.now_s() + LEAD_S, durations_s=(20.0,)))
    assert spin_until(harness.node, lambda: harness.received), harness.logs()
    harness.push.publish(Float64(data=0.5))
    result = harness.result(handle).result
    assert result.outcome == ExecutePlan.Result.ABORTED_ON_DISTURBANCE, result.message


def test_a_controller_failure_ends_controller_failed(harness: Harness) -> None:
    from std_msgs.msg import Bool

    from raapwaste_msgs.action import ExecutePlan
    from tests.raapwaste_executor.fake_cell import LATCHED

    armed: list[Any] = []
    harness.node.create_subscription(Bool, '/fake/fail_armed', armed.append, LATCHED)
    assert spin_until(harness.node, lambda: harness.fail_next.get_subscription_count() > 0)
    harness.fail_next.publish(Bool(data=True))
    assert spin_until(harness.node, lambda: armed), harness.logs()
    result = harness.result(harness.send(make_plan(harness.now_s() + LEAD_S))).result
    assert result.outcome == ExecutePlan.Result.CONTROLLER_FAILED, result.message
    assert 'injected failure' in result.message and result.segments_completed == 0


def test_protective_stop_latches_until_reset(harness: Harness) -> None:
    from diagnostic_msgs.msg import DiagnosticArray

    from raapwaste_msgs.action import ExecutePlan

    diagnostics: list[Any] = []
    harness.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    handle = harness.send(make_plan(harness.now_s() + LEAD_S, durations_s=(20.0,)))
    assert spin_until(harness.node, lambda: harness.received), harness.logs()
    assert harness.call(harness.stop).success
    result = harness.result(handle).result
    assert result.outcome == ExecutePlan.Result.PROTECTIVELY_STOPPED, result.message
    refused = harness.result(harness.send(make_plan(harness.now_s() + LEAD_S))).result
    assert refused.outcome == ExecutePlan.Result.PROTECTIVELY_STOPPED
    assert spin_until(harness.node, lambda: any(
        s.level == s.ERROR for d in diagnostics for s in d.status))
    assert harness.call(harness.reset).success
    after = harness.result(harness.send(make_plan(harness.now_s() - 1.0))).result
    assert after.outcome == ExecutePlan.Result.LATE  # checked again, no longer latched


def test_a_goal_sent_while_a_plan_runs_waits_behind_it(harness: Harness) -> None:
    from raapwaste_msgs.action import ExecutePlan

    start_s = harness.now_s() + LEAD_S
    first = harness.send(make_plan(start_s))
    # The next plan starts where the first ends (q = 0.2 at +1 s). These segments carry no
    # stamp (they start on receipt), so it begins once the first has SUCCEEDED: give it time.
    second = harness.send(make_plan(start_s + 3.0, q0=0.2, object_id=4))
    harness.send(make_plan(start_s + 6.0, q0=0.4, object_id=5), accepted=False)
    assert harness.result(first).result.outcome == ExecutePlan.Result.SUCCEEDED, harness.logs()
    result = harness.result(second).result
    assert result.outcome == ExecutePlan.Result.SUCCEEDED, result.message + harness.logs()
    assert result.segments_completed == 2
    assert spin_until(harness.node, lambda: len(harness.received) == 4), harness.logs()


def test_the_goal_queued_behind_a_cancelled_plan_is_void(harness: Harness) -> None:
    from action_msgs.msg import GoalStatus

    from raapwaste_msgs.action import ExecutePlan

    start_s = harness.now_s() + LEAD_S
    first = harness.send(make_plan(start_s, durations_s=(20.0,)))
    second = harness.send(make_plan(start_s + 20.3, q0=0.1, object_id=4))
    assert spin_until(harness.node, lambda: harness.received), harness.logs()
    cancel = first.cancel_goal_async()
    assert spin_until(harness.node, cancel.done)
    assert harness.result(first).result.outcome == ExecutePlan.Result.CANCELLED
    wrapped = harness.result(second)
    assert wrapped.result.outcome == ExecutePlan.Result.CANCELLED, wrapped.result.message
    assert 'the plan before it ended CANCELLED' in wrapped.result.message
    assert wrapped.status == GoalStatus.STATUS_ABORTED  # nobody asked to cancel it
    # A new goal is taken again at once.
    late = harness.result(harness.send(make_plan(harness.now_s() - 1.0))).result
    assert late.outcome == ExecutePlan.Result.LATE
