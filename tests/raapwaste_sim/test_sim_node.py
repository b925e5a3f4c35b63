"""The sim node in-process: clock, joint states, events, the controller action, the gripper."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip('rclpy')

from rclpy.action import ActionClient  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image, JointState  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectoryPoint  # noqa: E402

from raapwaste_msgs.action import FollowJointTrajectory  # noqa: E402
from raapwaste_msgs.msg import DetectedObjectArray, GripperCommand, GripperState, SimEvent  # noqa: E402
from raapwaste_msgs.srv import CommandGripper  # noqa: E402
from raapwaste_robots import load_robot  # noqa: E402
from raapwaste_runtime.parameters import check_value  # noqa: E402
from raapwaste_sim import conversions as conv  # noqa: E402
from raapwaste_sim.settings import SIM_PARAMS  # noqa: E402
from tests.ros_helpers import spinning  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def wait_for(predicate: Callable[[], bool], timeout_s: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


@pytest.fixture
def graph(rclpy_context: object) -> Iterator[tuple[Node, dict[str, list]]]:
    from raapwaste_sim.node import SimNode

    sim = SimNode(parameter_overrides=[
        Parameter('real_time_factor', Parameter.Type.DOUBLE, 0.0),
        Parameter('placement_rate_per_min', Parameter.Type.DOUBLE, 120.0),
        Parameter('camera.rate_hz', Parameter.Type.DOUBLE, 2.0),
        Parameter('detector', Parameter.Type.STRING, 'ground_truth')])
    client = Node('sim_test_client')
    got: dict[str, list] = {k: [] for k in ('clock', 'joints', 'events', 'image', 'info',
                                            'detections')}
    for topic, kind, key in [('/clock', Clock, 'clock'), ('/joint_states', JointState, 'joints'),
                             ('/raapwaste/sim/events', SimEvent, 'events'),
                             ('/camera/image_raw', Image, 'image'),
                             ('/camera/camera_info', CameraInfo, 'info'),
                             ('/raapwaste/detections', DetectedObjectArray, 'detections')]:
        qos = qos_profile_sensor_data if key == 'image' else 10
        client.create_subscription(kind, topic, lambda m, k=key: got[k].append(m), qos)
    with spinning(sim, client, threads=6):
        yield client, got


def test_sim_yaml_holds_every_parameter_in_range() -> None:
    values = yaml.safe_load((REPO / 'config' / 'sim.yaml').read_text())
    params = values['raapwaste_sim']['ros__parameters']
    assert set(params) == {spec.name for spec in SIM_PARAMS}
    for spec in SIM_PARAMS:
        check_value(spec, params[spec.name])


def test_node_publishes_clock_joints_events_camera_and_truth(
        graph: tuple[Node, dict[str, list]]) -> None:
    _, got = graph
    assert wait_for(lambda: len(got['clock']) > 10 and got['joints'] and got['image']
                    and any(e.event == SimEvent.SPAWNED for e in got['events'])
                    and got['detections'])
    stamps = [c.clock.sec + 1e-9 * c.clock.nanosec for c in got['clock']]
    assert stamps == sorted(stamps)
    model = load_robot('ur5e', 'vacuum')
    assert list(got['joints'][-1].name) == list(model.joint_names)
    image, info = got['image'][0], got['info'][0]
    assert (image.width, image.height, image.encoding) == (640, 480, 'rgb8')
    assert info.k[0] > 0.0 and info.width == 640
    detection = got['detections'][0].objects[0]
    assert detection.material in ('stone', 'wood', 'plastic') and len(detection.contour.points)


def test_controller_action_rejects_at_goal_response_and_executes(
        graph: tuple[Node, dict[str, list]]) -> None:
    client, got = graph
    action = ActionClient(client, FollowJointTrajectory,
                          '/joint_trajectory_controller/follow_joint_trajectory')
    assert action.wait_for_server(timeout_sec=10.0)
    model = load_robot('ur5e', 'vacuum')

    def send(names: list[str], positions: list[float]) -> FollowJointTrajectory.Result | None:
        """The result, or None when the goal was rejected at goal response (as JTC does)."""
        goal = FollowJointTrajectory.Goal()
        goal.trajectory.joint_names = names
        point = JointTrajectoryPoint(positions=positions)
        point.time_from_start.sec = 1
        goal.trajectory.points = [point]
        handle_future = action.send_goal_async(goal)
        assert wait_for(handle_future.done)
        if not handle_future.result().accepted:
            return None
        result_future = handle_future.result().get_result_async()
        assert wait_for(result_future.done)
        return result_future.result().result

    assert send(['nope'], [0.0]) is None  # a partial goal
    names = list(model.joint_names)
    assert send(names[:-1] + ['nope'], [0.0] * len(names)) is None  # an unknown joint
    target = list(model.place_configurations['bin_stone'])
    good = send(names, target)
    assert good is not None and good.error_code == FollowJointTrajectory.Result.SUCCESSFUL
    assert wait_for(lambda: abs(got['joints'][-1].position[0] - target[0]) < 1e-6)


def test_gripper_service_drives_the_common_interface(
        graph: tuple[Node, dict[str, list]]) -> None:
    client, _ = graph
    service = client.create_client(CommandGripper, '/gripper/command')
    assert service.wait_for_service(timeout_sec=10.0)
    request = CommandGripper.Request()
    request.command = GripperCommand(action=GripperCommand.ACTION_GRASP, pressure_pa=-60000.0)
    future = service.call_async(request)
    assert wait_for(future.done)
    response = future.result()
    assert response.success and response.state.gripper_type == response.state.GRIPPER_VACUUM
    request.command = GripperCommand(action=GripperCommand.ACTION_GRASP,
                                     pressure_pa=float('nan'))
    future = service.call_async(request)
    assert wait_for(future.done)
    assert not future.result().success and 'pressure_pa' in future.result().message


def test_push_service_disturbs_the_joints(graph: tuple[Node, dict[str, list]]) -> None:
    client, got = graph
    service = client.create_client(Trigger, '/raapwaste/sim/push')
    assert service.wait_for_service(timeout_sec=10.0)
    assert wait_for(lambda: bool(got['joints']))
    before = got['joints'][-1].position[0]
    future = service.call_async(Trigger.Request())
    assert wait_for(future.done) and future.result().success
    assert wait_for(lambda: abs(got['joints'][-1].position[0] - before - 0.2) < 1e-6)


_s = conv.time_to_s
_time = conv.s_to_time  # rounds to the nanosecond: a truncated execute_at could be 1 ns early


def test_a_timed_gripper_command_acts_when_the_sim_clock_reaches_its_time(
        graph: tuple[Node, dict[str, list]]) -> None:
    client, _ = graph
    states: list[GripperState] = []
    client.create_subscription(GripperState, '/gripper/state', states.append, 100)
    service = client.create_client(CommandGripper, '/gripper/command')
    assert service.wait_for_service(timeout_sec=10.0)

    def call(request: CommandGripper.Request) -> CommandGripper.Response:
        future = service.call_async(request)
        assert wait_for(future.done)
        return future.result()

    now_s = _s(call(CommandGripper.Request()).state.header.stamp)  # NONE: the clock now
    execute_at_s = now_s + 5.0  # sim s: far beyond the round trip even at full speed
    grasp = GripperCommand(action=GripperCommand.ACTION_GRASP, pressure_pa=-60000.0)
    answer = call(CommandGripper.Request(command=grasp, execute_at=_time(execute_at_s)))
    assert answer.success and answer.queued and 'queued' in answer.message
    assert answer.state.pressure_pa == 0.0  # the state now, before the grasp
    assert wait_for(lambda: bool(states) and _s(states[-1].header.stamp) > execute_at_s + 0.2)
    stamped = [(_s(m.header.stamp), m.pressure_pa) for m in list(states)]
    # Published after each step: a state stamped t shows the commands applied before the
    # step that ended at t, so the first one with suction is one step after execute_at.
    assert all(p == 0.0 for t, p in stamped if t < execute_at_s - 1e-6)
    assert all(p < 0.0 for t, p in stamped if t >= execute_at_s + 0.01)
    assert any(t < execute_at_s for t, _ in stamped)
    # A time already passed: applied at once, and the answer says so.
    release = GripperCommand(action=GripperCommand.ACTION_RELEASE)
    answer = call(CommandGripper.Request(command=release, execute_at=_time(now_s + 1.0)))
    assert answer.success and not answer.queued and 'had passed' in answer.message
    assert answer.state.pressure_pa == 0.0
    # A clear (ACTION_NONE, at once) drops what is queued.
    later_s = _s(answer.state.header.stamp) + 5.0
    assert call(CommandGripper.Request(command=grasp, execute_at=_time(later_s))).queued
    answer = call(CommandGripper.Request(clear_queued=True))
    assert answer.success and '1 queued command(s) dropped' in answer.message
