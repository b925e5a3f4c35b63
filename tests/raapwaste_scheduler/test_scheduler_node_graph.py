"""The scheduler node in its own process: grasps in over DDS, plans out of GetPlan equal to
the library's, bad requests answered with a reason, the rule switched at run time."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.raapwaste_scheduler.scheduler_scenes import reach_x_m, robot_and_world
from tests.ros_helpers import NodeProcess

pytestmark = pytest.mark.graph

TIMEOUT_S = 30.0
ROBOT = 'gantry'
T_START_S = 100.0
OFFSETS = ((-0.2, 0.0, 'stone'), (0.0, 0.05, 'wood'), (-0.4, -0.05, 'plastic'))


def spin_until(node: Any, done: Callable[[], Any], timeout_s: float = TIMEOUT_S) -> bool:
    import rclpy

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not done():
        rclpy.spin_once(node, timeout_sec=0.05)
    return bool(done())


@pytest.fixture
def scheduler_process(ros_domain: int, tmp_path: Path) -> Any:
    process = NodeProcess([sys.executable, '-m', 'raapwaste_scheduler.node', '--ros-args',
                           '-p', 'use_sim_time:=false', '-p', f'robot:={ROBOT}',
                           '-p', 'diagnostics_period_s:=0.1'], 'scheduler', tmp_path)
    yield process
    assert process.alive(), process.output()  # no request may take the node down
    process.stop()


class Client:
    """A test node with the scheduler's topic, service and diagnostics."""

    def __init__(self, context: Any, process: NodeProcess) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node

        from raapwaste_msgs.msg import GraspCandidateArray
        from raapwaste_msgs.srv import GetPlan

        self.process = process
        self.node = Node('scheduler_test_client', context=context)
        self.grasps = self.node.create_publisher(GraspCandidateArray, '/raapwaste/grasps', 10)
        self.get_plan = self.node.create_client(GetPlan, '/raapwaste/get_plan')
        self.diagnostics: list[Any] = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                      self.diagnostics.append, 10)
        assert spin_until(self.node, self.get_plan.service_is_ready), process.output()

    def queue_size(self) -> int:
        if not self.diagnostics:
            return -1
        values = {kv.key: kv.value for kv in self.diagnostics[-1].status[0].values}
        return int(values['queue_size'])

    def push(self, count: int) -> None:
        """Publish the scene's grasps until the node reports them queued."""
        msg = grasp_array()
        msg.candidates = msg.candidates[:count]
        assert spin_until(self.node, lambda: self.grasps.get_subscription_count() > 0)
        self.grasps.publish(msg)
        assert spin_until(self.node, lambda: self.queue_size() == count), self.process.output()

    def call(self, request: Any) -> Any:
        future = self.get_plan.call_async(request)
        assert spin_until(self.node, future.done), self.process.output()
        return future.result()


@pytest.fixture
def client(rclpy_context: Any, scheduler_process: NodeProcess) -> Any:
    test_client = Client(rclpy_context, scheduler_process)
    yield test_client
    test_client.node.destroy_node()


def robot() -> Any:
    loaded = robot_and_world(ROBOT)
    assert loaded is not None
    return loaded[0]


def grasp_array() -> Any:
    """Three vacuum grasps near the robot's home tool position, detected at the start time."""
    from raapwaste_msgs.msg import GraspCandidate, GraspCandidateArray
    from raapwaste_runtime.stamps import s_to_time
    from raapwaste_scheduler.conversions import pose_msg
    from raapwaste_scheduler.records import top_down_pose

    x = reach_x_m(robot())
    out = GraspCandidateArray()
    for i, (dx, dy, material) in enumerate(OFFSETS):
        cand = GraspCandidate(object_id=i, material=material,
                              gripper_type=GraspCandidate.GRIPPER_VACUUM,
                              pose=pose_msg(top_down_pose(x + dx, dy, 0.04, 0.0)))
        cand.header.stamp = s_to_time(T_START_S)
        cand.header.frame_id = 'conveyor'
        cand.conveyor_velocity.x = 0.35
        out.candidates.append(cand)
    return out


def request(positions: list[float] | None = None, names: list[str] | None = None,
            exclude: str = '') -> Any:
    from raapwaste_msgs.srv import GetPlan
    from raapwaste_runtime.stamps import s_to_time

    req = GetPlan.Request(start_time=s_to_time(T_START_S), exclude_object_ids_csv=exclude)
    req.start_state.name = list(robot().joint_names) if names is None else names
    req.start_state.position = robot().home.tolist() if positions is None else positions
    return req


def test_plan_over_dds_equals_the_library_plan(client: Client) -> None:
    from raapwaste_executor.conversions import plan_from_msg
    from raapwaste_scheduler.config import SchedulerConfig
    from raapwaste_scheduler.conversions import grasp_from_msg
    from raapwaste_scheduler.records import ManipulationPlan
    from raapwaste_scheduler.scheduler import Scheduler

    client.push(len(OFFSETS))
    reply = client.call(request())
    assert reply.has_plan, reply.reason
    assert reply.decision_latency_s > 0.0
    loaded = robot_and_world(ROBOT)
    assert loaded is not None
    library = Scheduler(*loaded, SchedulerConfig())  # the node's defaults
    for msg in grasp_array().candidates:
        library.push(grasp_from_msg(msg))  # type: ignore[arg-type]
    expected = library.decide(robot().home, T_START_S)
    assert isinstance(expected, ManipulationPlan)
    plan = reply.plan
    assert plan.object_id == expected.object_id and plan.rule == 'SPT'
    assert plan.start_time.sec + plan.start_time.nanosec * 1e-9 == pytest.approx(
        expected.start_time_s, abs=1e-9)
    got = plan_from_msg(plan)  # the record the executor runs
    assert [s.name for s in got.segments] == [s.name for s in expected.segments]
    assert got.initial_gripper_command == expected.initial_gripper_command
    for seg, ref in zip(got.segments, expected.segments, strict=True):
        assert seg.t_offset_s == pytest.approx(ref.t_offset_s, abs=1e-8), seg.name
        assert seg.gripper_command_at_end == ref.gripper_command_at_end, seg.name
        for attr in ('time_from_start_s', 'positions', 'velocities', 'accelerations'):
            assert np.allclose([getattr(p, attr) for p in seg.trajectory.points],
                               [getattr(p, attr) for p in ref.trajectory.points],
                               atol=1e-8), (seg.name, attr)
    tracking = plan.segments[1]
    assert tracking.name == 'tracking'
    assert tracking.gripper_command_at_end.action == tracking.gripper_command_at_end.ACTION_GRASP
    assert tracking.gripper_command_at_end.pressure_pa < 0.0  # suction on at contact
    assert plan.segments[4].gripper_command_at_end.action == \
        plan.segments[4].gripper_command_at_end.ACTION_RELEASE
    assert plan.material and plan.target_bin and plan.candidates_evaluated > 0


def test_empty_queue_is_answered_with_a_reason(client: Client) -> None:
    reply = client.call(request())
    assert not reply.has_plan and reply.failed_stage == reply.STAGE_QUEUE_EMPTY
    assert 'queue empty' in reply.reason


def test_bad_start_states_are_answered_with_a_reason(client: Client) -> None:
    client.push(1)
    dof = len(robot().joint_names)
    nan = client.call(request(positions=[math.nan] * dof))
    assert not nan.has_plan and nan.failed_stage == nan.STAGE_BAD_REQUEST
    assert 'finite' in nan.reason
    wrong = client.call(request(names=[f'j{i}' for i in range(dof)]))
    assert not wrong.has_plan and wrong.failed_stage == wrong.STAGE_BAD_REQUEST
    assert 'lacks joints' in wrong.reason
    short = client.call(request(positions=[0.0]))
    assert not short.has_plan and 'positions' in short.reason
    excluded = client.call(request(exclude='0'))
    assert not excluded.has_plan and 'excluded' in excluded.reason
    uneven = request()
    uneven.pick_before_object_ids = [0, 1]  # two objects, one time
    uneven.pick_before = [uneven.start_time]
    answer = client.call(uneven)
    assert not answer.has_plan and answer.failed_stage == answer.STAGE_BAD_REQUEST
    assert 'pick_before' in answer.reason
    held = request()
    held.pick_before_object_ids = [0]  # held by a robot that picks it before this one can
    held.pick_before = [held.start_time]
    assert not client.call(held).has_plan
    assert client.call(request()).has_plan  # the node is still serving


def test_a_released_object_is_planned_again(client: Client) -> None:
    client.push(1)  # one object: claimed by the first plan
    first = client.call(request())
    assert first.has_plan and not client.call(request()).has_plan
    again = request()
    again.release_object_ids = [first.plan.object_id]  # the caller dropped that plan
    second = client.call(again)
    assert second.has_plan and second.plan.object_id == first.plan.object_id


def test_rule_switched_at_run_time_through_the_parameter_service(client: Client) -> None:
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    params = AsyncParameterClient(client.node, 'raapwaste_scheduler')
    assert spin_until(client.node, lambda: params.services_are_ready()), client.process.output()

    def set_one(name: str, value: Any) -> Any:
        future = params.set_parameters([Parameter(name, value=value)])
        assert spin_until(client.node, future.done)
        return future.result().results[0]

    assert not set_one('rule', 'fastest_first').successful
    refused = set_one('projection_count', 5)
    assert not refused.successful  # only the rule changes at run time
    assert set_one('rule', 'fifo').successful
    client.push(len(OFFSETS))
    reply = client.call(request())
    assert reply.has_plan, reply.reason
    assert reply.plan.rule == 'FIFO' and reply.plan.object_id == 0  # the first that arrived
