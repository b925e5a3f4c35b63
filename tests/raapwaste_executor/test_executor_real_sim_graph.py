"""The executor node against the REAL sim node (pybullet cell, JTC-like controller, gripper).

Each test runs ``raapwaste_sim`` (UR5e, no objects, no camera) and ``raapwaste_executor`` as
processes on its own ROS_DOMAIN_ID and drives the ExecutePlan action with small plans built
from the measured joint state: a late plan, a push injected through ``/raapwaste/sim/push``,
a goal the sim's controller refuses, and a cancel. What moved is judged from ``/joint_states``.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.raapwaste_executor.test_executor_node_graph import spin_until
from tests.ros_helpers import NodeProcess

pytestmark = pytest.mark.graph

PUSH_RAD = 0.5  # well past the executor's 0.2 rad disturbance threshold
# No config/sim.yaml: its node-specific values would win over these -p (wildcard) overrides;
# the declared defaults are the file's values.
SIM_COMMAND = [sys.executable, '-m', 'raapwaste_sim.node', '--ros-args',
               '--params-file', 'config/common.yaml',
               '-p', 'robot:=ur5e', '-p', 'placement_rate_per_min:=0.0',
               '-p', 'camera.enabled:=false', '-p', 'real_time_factor:=1.0',
               '-p', f'disturbance.offset:=[{PUSH_RAD}]', '-p', 'disturbance.duration_s:=1.0']
# The declared defaults (config/executor.yaml's values), but a 2 s timeout margin: these tests
# are not about timeouts, and a loaded machine can stall a result for most of a second.
EXECUTOR_COMMAND = [sys.executable, '-m', 'raapwaste_executor.node', '--ros-args',
                    '--params-file', 'config/common.yaml', '-p', 'use_sim_time:=true',
                    '-p', 'timeout_margin_s:=2.0']


class Cell:
    """The test's side: an ExecutePlan client on sim time, the joint states, the push."""

    def __init__(self, context: Any, processes: list[NodeProcess]) -> None:
        from rclpy.action import ActionClient
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Trigger

        from raapwaste_msgs.action import ExecutePlan

        self.processes = processes
        self.node = Node('executor_real_sim_test', context=context,
                         parameter_overrides=[Parameter('use_sim_time', value=True)])
        self.client = ActionClient(self.node, ExecutePlan, '/raapwaste/execute_plan')
        self.push = self.node.create_client(Trigger, '/raapwaste/sim/push')
        self.states: list[Any] = []
        self.node.create_subscription(JointState, '/joint_states', self.states.append, 100)
        assert spin_until(self.node, lambda: self.client.server_is_ready() and self.states and
                          self.now_s() > 1.0, timeout_s=60.0), self.logs()
        # Warm-up: a plan that does not move. The first goal, result and service answer on a
        # fresh graph can take a second (discovery of their reply channels on a loaded
        # machine); the tests are about what follows, so that wait is taken here.
        self.result(self.send(self.plan(self.now_s() + 3.0, delta_rad=0.0, duration_s=0.4)))

    def logs(self) -> str:
        return '\n'.join(f'--- {p.name}\n{p.output()[-4000:]}' for p in self.processes)

    def now_s(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def positions(self) -> list[float]:
        return list(self.states[-1].position)

    def plan(self, start_s: float, delta_rad: float = 0.3, duration_s: float = 2.0,
             joints: int | None = None) -> Any:
        """Out by ``delta_rad`` on the first joint and back, each half stamped on the timeline
        (as the scheduler's segments are); ``joints`` keeps only the first n joint names."""
        from std_msgs.msg import Header
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        from raapwaste_msgs.msg import ManipulationPlan, PlanSegment
        from raapwaste_runtime.stamps import s_to_duration, s_to_time

        names = list(self.states[-1].name)[:joints]
        q0 = self.positions()[:len(names)]
        plan = ManipulationPlan(object_id=1, start_time=s_to_time(start_s))
        half_s = duration_s / 2.0
        for i, (a, b) in enumerate(((0.0, delta_rad), (delta_rad, 0.0))):
            points = []
            for k in range(21):
                u = k / 20
                s = 10 * u**3 - 15 * u**4 + 6 * u**5  # smoothstep: at rest at both ends
                ds = (30 * u**2 - 60 * u**3 + 30 * u**4) / half_s
                q = list(q0)
                q[0] += a + (b - a) * s
                qd = [0.0] * len(names)
                qd[0] = (b - a) * ds
                points.append(JointTrajectoryPoint(positions=q, velocities=qd,
                                                   time_from_start=s_to_duration(u * half_s)))
            header = Header(stamp=s_to_time(start_s + i * half_s))
            plan.segments.append(PlanSegment(
                name='approach' if i == 0 else 'retreat', t_offset=s_to_duration(i * half_s),
                trajectory=JointTrajectory(header=header, joint_names=names, points=points)))
        return plan

    def send(self, plan: Any) -> Any:
        from raapwaste_msgs.action import ExecutePlan

        future = self.client.send_goal_async(ExecutePlan.Goal(plan=plan))
        assert spin_until(self.node, future.done), self.logs()
        handle = future.result()
        assert handle.accepted, self.logs()
        return handle

    def result(self, handle: Any) -> Any:
        future = handle.get_result_async()
        assert spin_until(self.node, future.done, timeout_s=60.0), self.logs()
        return future.result()

    def spin_for(self, sim_s: float) -> None:
        end_s = self.now_s() + sim_s
        spin_until(self.node, lambda: self.now_s() >= end_s)

    def standstill(self) -> bool:
        return max(abs(v) for v in self.states[-1].velocity) < 1e-3


@pytest.fixture
def cell(ros_domain: int, rclpy_context: Any, tmp_path: Path) -> Iterator[Cell]:
    sim = NodeProcess(SIM_COMMAND, 'raapwaste_sim', tmp_path)
    executor = NodeProcess(EXECUTOR_COMMAND, 'raapwaste_executor', tmp_path)
    try:
        harness = Cell(rclpy_context, [sim, executor])
        yield harness
        harness.node.destroy_node()
    finally:
        code = executor.stop()
        sim.stop()
    assert code == 0, f'exit code {code}\n' + executor.log_path.read_text()


def test_a_stamped_plan_runs_on_the_real_controller_and_returns(cell: Cell) -> None:
    from raapwaste_msgs.action import ExecutePlan

    home = cell.positions()
    result = cell.result(cell.send(cell.plan(cell.now_s() + 1.0))).result
    assert result.outcome == ExecutePlan.Result.SUCCEEDED, result.message + cell.logs()
    assert result.segments_completed == 2 and not result.object_held
    assert cell.positions() == pytest.approx(home, abs=0.01)


def test_a_late_plan_is_refused_and_the_robot_stays(cell: Cell) -> None:
    from raapwaste_msgs.action import ExecutePlan

    before = cell.positions()
    result = cell.result(cell.send(cell.plan(cell.now_s() - 0.5))).result
    assert result.outcome == ExecutePlan.Result.LATE, result.message
    cell.spin_for(0.5)
    assert cell.positions() == pytest.approx(before, abs=1e-6)


def test_a_push_in_the_sim_aborts_on_disturbance_and_stops_the_robot(cell: Cell) -> None:
    from std_srvs.srv import Trigger

    from raapwaste_msgs.action import ExecutePlan

    handle = cell.send(cell.plan(cell.now_s() + 1.0, delta_rad=0.4, duration_s=8.0))
    cell.spin_for(2.0)  # under way
    assert spin_until(cell.node, cell.push.service_is_ready)
    pushed = cell.push.call_async(Trigger.Request())
    assert spin_until(cell.node, pushed.done) and pushed.result().success
    result = cell.result(handle).result
    assert result.outcome == ExecutePlan.Result.ABORTED_ON_DISTURBANCE, result.message
    assert 'tracking error' in result.message
    cell.spin_for(1.5)  # the push is over; the robot holds where it was stopped
    assert cell.standstill()


def test_a_plan_for_other_joints_is_refused_before_the_controller_sees_it(cell: Cell) -> None:
    from raapwaste_msgs.action import ExecutePlan

    # Only the first joint: not the robot's joints, so the executor's limit check refuses it
    # (joint_trajectory_controller would refuse the partial goal at goal response).
    result = cell.result(cell.send(cell.plan(cell.now_s() + 1.0, joints=1))).result
    assert result.outcome == ExecutePlan.Result.INVALID_PLAN, result.message
    assert "are not the robot's" in result.message and result.segments_completed == 0


def test_cancel_stops_the_real_robot_and_ends_cancelled(cell: Cell) -> None:
    from action_msgs.msg import GoalStatus

    from raapwaste_msgs.action import ExecutePlan

    start = cell.positions()
    handle = cell.send(cell.plan(cell.now_s() + 1.0, delta_rad=0.4, duration_s=8.0))
    cell.spin_for(2.5)  # under way
    cancel = handle.cancel_goal_async()
    assert spin_until(cell.node, cancel.done)
    wrapped = cell.result(handle)
    assert wrapped.result.outcome == ExecutePlan.Result.CANCELLED, wrapped.result.message
    assert wrapped.status == GoalStatus.STATUS_CANCELED
    cell.spin_for(1.0)
    stopped = cell.positions()
    assert cell.standstill()
    assert 0.01 < stopped[0] - start[0] < 0.4  # stopped part of the way out
    cell.spin_for(1.0)
    assert cell.positions() == pytest.approx(stopped, abs=1e-4)
