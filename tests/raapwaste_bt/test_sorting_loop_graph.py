"""The closed loop across processes: sorting controller → executor → fake cell, with a fake
scheduler in the test process. Objects are sorted, and plans are pipelined over ROS."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.ros_helpers import REPO, NodeProcess

pytestmark = pytest.mark.graph

OBJECTS = 3
SEGMENT_S = 0.5


def make_plan(object_id: int, request: Any) -> Any:
    """tracking (+0.05 rad on j1, grasp) then retreat (back, release), from the start state."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from raapwaste_msgs.msg import GripperCommand, ManipulationPlan, PlanSegment
    from raapwaste_runtime.stamps import s_to_duration

    state = request.start_state
    q0 = dict(zip(state.name, state.position, strict=True))
    names = ['j1', 'j2']
    plan = ManipulationPlan(object_id=object_id, start_time=request.start_time)
    for i, (name, action, dq) in enumerate([('tracking', GripperCommand.ACTION_GRASP, 0.05),
                                            ('retreat', GripperCommand.ACTION_RELEASE, 0.0)]):
        start = [q0['j1'] + (0.05 if i else 0.0), q0['j2']]
        end = [q0['j1'] + dq, q0['j2']]
        points = [JointTrajectoryPoint(positions=start, velocities=[0.0, 0.0]),
                  JointTrajectoryPoint(positions=end, velocities=[0.0, 0.0],
                                       time_from_start=s_to_duration(SEGMENT_S))]
        plan.segments.append(PlanSegment(
            name=name, t_offset=s_to_duration(i * SEGMENT_S),
            trajectory=JointTrajectory(joint_names=names, points=points),
            gripper_command_at_end=GripperCommand(action=action, pressure_pa=-6e4)))
    return plan


def test_objects_are_sorted_with_pipelined_plans(ros_domain: int, rclpy_context: Any,
                                                 tmp_path: Path) -> None:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from raapwaste_msgs.srv import GetPlan
    from tests.raapwaste_executor.fake_cell import COMMAND, EXECUTOR_COMMAND

    processes = [
        NodeProcess(COMMAND, 'fake_cell', tmp_path),
        # A 2 s timeout margin: a stall of this shared machine is not what this test is about.
        NodeProcess(EXECUTOR_COMMAND + ['-p', 'timeout_margin_s:=2.0'], 'raapwaste_executor',
                    tmp_path),
        NodeProcess([sys.executable, '-m', 'raapwaste_bt.node', '--ros-args', '--params-file',
                     'config/common.yaml', '--params-file', 'config/sorting_controller.yaml'],
                    'sorting_controller', tmp_path)]
    node = rclpy.create_node('fake_scheduler', context=rclpy_context)
    planned: list[tuple[Any, Any]] = []
    sorted_count = [0]

    def on_get_plan(request: Any, response: Any) -> Any:
        # A fresh object each time (the controller excludes the one running when it
        # pipelines), a few more than needed so one dropped plan does not end the test.
        if len(planned) >= OBJECTS + 10:
            response.has_plan, response.reason = False, 'queue empty'
            return response
        response.has_plan, response.plan = True, make_plan(len(planned) + 1, request)
        planned.append((request, response.plan))
        return response

    def on_diagnostics(msg: Any) -> None:
        for status in msg.status:
            if status.name.startswith('raapwaste_sorting_controller'):
                values = {kv.key: kv.value for kv in status.values}
                sorted_count[0] = int(values.get('sorted', 0))

    node.create_service(GetPlan, '/raapwaste/get_plan', on_get_plan)
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)

    def logs() -> str:
        return '\n'.join(f'--- {p.name}\n{p.output()}' for p in processes)

    try:
        deadline = time.monotonic() + 90.0
        while time.monotonic() < deadline and sorted_count[0] < OBJECTS:
            rclpy.spin_once(node, timeout_sec=0.05)
        assert sorted_count[0] == OBJECTS, logs()
        # Later plans were asked for from the previous plan's end state, at its end time
        # plus the handover margin (or more: the margin grows with the measured lag), while
        # it ran (a loaded machine may drop one in time).
        margin_s = yaml.safe_load((REPO / 'config' / 'common.yaml').read_text())[
            '/**']['ros__parameters']['handover_margin_s']
        pipelined = 0
        for (_, previous), (request, _) in zip(planned, planned[1:], strict=False):
            last = previous.segments[-1]
            end_s = (previous.start_time.sec + previous.start_time.nanosec * 1e-9
                     + last.t_offset.sec + last.t_offset.nanosec * 1e-9 + SEGMENT_S)
            start_s = request.start_time.sec + request.start_time.nanosec * 1e-9
            if end_s + margin_s - 1e-6 <= start_s < end_s + 2.0:
                assert list(request.start_state.position) == \
                    list(last.trajectory.points[-1].positions)
                pipelined += 1
        assert pipelined >= 1, logs()
    finally:
        node.destroy_node()
        for process in processes:
            process.stop()
