"""The sorting-controller node in its own process: it asks for plans and shows its tree.

The node only ticks once the executor and the scheduler are there; the test stands in for both
(an ExecutePlan server that is never used: the scheduler has no plan).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import pytest

from tests.ros_helpers import NodeProcess

pytestmark = pytest.mark.graph


def test_the_node_asks_the_scheduler_and_publishes_its_tree(
        ros_domain: int, rclpy_context: Any, tmp_path: Path) -> None:
    import rclpy
    from builtin_interfaces.msg import Time
    from rclpy.action import ActionServer
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from raapwaste_msgs.action import ExecutePlan
    from raapwaste_msgs.srv import GetPlan

    process = NodeProcess(
        [sys.executable, '-m', 'raapwaste_bt.node', '--ros-args', '--params-file',
         'config/sorting_controller.yaml', '-p', 'use_sim_time:=true'],
        'sorting_controller', tmp_path)
    node = rclpy.create_node('bt_test_peer', context=rclpy_context)
    requests: list[Any] = []
    snapshots: list[str] = []

    def on_get_plan(request: Any, response: Any) -> Any:
        requests.append(request)
        response.has_plan = False
        response.failed_stage = GetPlan.Response.STAGE_QUEUE_EMPTY
        response.reason = 'queue empty'
        return response

    node.create_service(GetPlan, '/raapwaste/get_plan', on_get_plan)
    ActionServer(node, ExecutePlan, '/raapwaste/execute_plan',
                 lambda handle: (handle.abort(), ExecutePlan.Result())[1])
    node.create_subscription(String, '/raapwaste/bt/snapshot',
                             lambda m: snapshots.append(m.data), 10)
    clock = node.create_publisher(Clock, '/clock', 10)
    joints = node.create_publisher(JointState, '/joint_states', 10)
    try:
        t_s = 50.0
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not (len(requests) >= 2 and snapshots):
            t_s += 0.02
            stamp = Time(sec=int(t_s), nanosec=int((t_s % 1) * 1e9))
            clock.publish(Clock(clock=stamp))
            joints.publish(JointState(name=['a'], position=[0.0]))
            rclpy.spin_once(node, timeout_sec=0.02)
        assert len(requests) >= 2, process.output()
        assert requests[0].start_state.name == ['a']
        start_s = requests[0].start_time.sec + requests[0].start_time.nanosec * 1e-9
        assert 50.0 < start_s < t_s + 1.0  # on the sim clock, not the wall clock
        assert snapshots and 'Obtain plan' in snapshots[-1]
    finally:
        node.destroy_node()
        code = process.stop()
        assert code == 0, process.log_path.read_text()


def test_a_bad_parameter_is_refused_naming_it(ros_domain: int, tmp_path: Path) -> None:
    process = NodeProcess([sys.executable, '-m', 'raapwaste_bt.node', '--ros-args', '-p',
                           'max_attempts:=0'], 'sorting_controller_bad', tmp_path)
    assert process.proc.wait(timeout=60) == 2
    assert 'max_attempts' in process.output()
    process.stop()
