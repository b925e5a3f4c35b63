"""raapwaste-sim: the pybullet sorting cell as a ROS 2 node (a thin adapter on SimWorld)."""

from __future__ import annotations

import functools
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy._rclpy_pybind11 import RCLError
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from raapwaste_msgs.action import FollowJointTrajectory
from raapwaste_msgs.msg import DetectedObjectArray, GripperState, SimEvent
from raapwaste_msgs.srv import CommandGripper
from raapwaste_robots.line import station_name
from raapwaste_runtime.diagnostic_names import SIM_CONTACTS, SIM_PACING
from raapwaste_runtime.node_main import ACTION_RESULT_TIMEOUT_S, ConfigurationError, run_node
from raapwaste_runtime.pace_report import PACE_TOPIC
from raapwaste_runtime.parameters import declare_parameters
from raapwaste_sim import conversions as conv
from raapwaste_sim.contacts import ContactSummary
from raapwaste_sim.controller import GoalHandle, GoalStatus
from raapwaste_sim.errors import SimConfigError
from raapwaste_sim.events import ground_truth_detections
from raapwaste_sim.gripper import GripperCommandError
from raapwaste_sim.gripper_schedule import GripperSchedule
from raapwaste_sim.pacing import STEPS_PER_BATCH, Pacer
from raapwaste_sim.rates import RateSchedule
from raapwaste_sim.settings import (
    NODE_NAME,
    SIM_PARAMS,
    build_line_world,
    line_settings,
    station_offsets,
)

# A robot's names, after its prefix: '/' alone, '/robot<k>/' in a line.
CONTROLLER_ACTION = 'joint_trajectory_controller/follow_joint_trajectory'
GRIPPER_SERVICE = 'gripper/command'
PUSH_SERVICE = 'raapwaste/sim/push'
_FEEDBACK_PERIOD_S = 0.05  # wall time between action feedback messages
_POLL_S = 0.002
_PACE_POLL_S = 0.0005  # wall time between two looks at a lagging node's pace
_DIAGNOSTICS_PERIOD_S = 0.25  # wall time between two /diagnostics messages


@dataclass
class _StationPorts:
    """One robot's publishers, action server and gripper queue (a line has one per robot)."""

    index: int
    joints: Any
    gripper: Any
    queue: GripperSchedule = field(default_factory=GripperSchedule)
    """Its timed gripper commands."""
    action: Any = None


class SimNode(Node):
    """Node ``raapwaste_sim``: runs the cell and owns the simulation clock.

    The physics runs in its own thread at ``real_time_factor`` (the node itself runs on wall
    time: ``use_sim_time`` is forced false, it is the clock's source).

    Publishers: ``/clock`` (rosgraph_msgs/Clock, at ``clock.rate_hz`` of sim time),
    ``/joint_states`` (sensor_msgs/JointState), ``/camera/image_raw`` (sensor_msgs/Image, rgb8),
    ``/camera/depth/image_raw`` (Image, 32FC1 m, REP 118) and ``/camera/camera_info``
    (CameraInfo) at ``camera.rate_hz``, ``/raapwaste/sim/events``
    (SimEvent, ground truth, reliable, depth 1000), ``/gripper/state`` (GripperState), and with
    ``ground_truth_detections`` ``/raapwaste/detections`` (DetectedObjectArray from the sim
    state, each object once, when its centre enters the camera's view).
    Action server: ``/joint_trajectory_controller/follow_joint_trajectory``
    (raapwaste_msgs/FollowJointTrajectory) with joint_trajectory_controller's semantics: every
    goal is accepted and rejected ones end *aborted* with their error code (so clients see it).
    Services: ``/gripper/command`` (CommandGripper) through the common gripper interface,
    timed: a command with ``execute_at`` in the future is queued and applied at the step whose
    sim time reaches it, in the stepping loop under the lock (``raapwaste_sim.gripper_schedule``
    has the rules; ``clear_queued`` drops the queue); the answer comes at once;
    ``/raapwaste/sim/push`` (std_srvs/Trigger) injects a disturbance: the joints are pushed by
    ``disturbance.offset`` for ``disturbance.duration_s`` (for executor tests).
    A line of robots (``robot: delta,ur5e``; ``raapwaste_sim.settings.line_settings``): one
    world, one clock, one camera and one stream of events, and each robot's joint states,
    gripper state and command, controller action and push service under ``/robot<k>/``
    (``/robot2/joint_states``, ...); the names above are a robot alone's.
    Parameters: see ``raapwaste_sim.settings.SIM_PARAMS`` and config/sim.yaml.
    """

    def __init__(self, **kwargs: object) -> None:
        super().__init__(NODE_NAME, **kwargs)  # type: ignore[arg-type]
        self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, False)])
        values = declare_parameters(self, SIM_PARAMS)
        try:
            stations = line_settings(values)
            self._settings = stations[0]
            self._world = build_line_world(stations, station_offsets(stations))
            self._world.setup()
        except SimConfigError as exc:
            raise ConfigurationError(str(exc)) from exc
        self._lock = threading.Lock()
        self._stop = threading.Event()
        group = ReentrantCallbackGroup()
        self._clock_pub = self.create_publisher(Clock, '/clock', 10)
        self._image_pub = self.create_publisher(Image, '/camera/image_raw',
                                                qos_profile_sensor_data)
        self._depth_pub = self.create_publisher(Image, '/camera/depth/image_raw',
                                                qos_profile_sensor_data)
        self._info_pub = self.create_publisher(CameraInfo, '/camera/camera_info', 10)
        self._event_pub = self.create_publisher(SimEvent, '/raapwaste/sim/events',
                                                QoSProfile(depth=1000))
        self._detection_pub = (
            self.create_publisher(DetectedObjectArray, '/raapwaste/detections', 10)
            if self._settings.ground_truth_detections else None)
        self._pacer = Pacer(self._settings.pace)
        self._pace_lock = threading.Lock()
        self.create_subscription(Header, PACE_TOPIC, self._on_pace, 100, callback_group=group)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # wall time: the figures flow however the sim's clock goes; often enough that a
        # contact in a trial's last instants reaches the report within the metrics' grace
        self.create_timer(_DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, callback_group=group,
                          clock=RosClock(clock_type=ClockType.STEADY_TIME))
        self._reported: set[int] = set()
        self._submitted: dict[int, GoalHandle] = {}  # by id() of the goal message
        self._goals_rejected = 0
        count = len(self._world.stations)
        self._stations = [self._station_ports(k, station_name(k, count), group)
                          for k in range(count)]
        self._thread = threading.Thread(target=self._run, name='sim-loop', daemon=True)
        self._thread.start()
        robots = ', '.join(f'{st.robot} + {st.gripper}' for st in stations)
        self.get_logger().info(
            f'sim running: {robots}, PR '
            f'{self._settings.sim.spawn.rate_per_min:g}/min, seed {self._settings.seed}, '
            f'real-time factor {self._settings.real_time_factor:g}')

    def _station_ports(self, index: int, name: str, group: ReentrantCallbackGroup
                       ) -> _StationPorts:
        """Robot ``index``'s topics, action and services, under ``/<name>/`` (a line's
        robot) or at the root (a robot alone)."""
        prefix = f'/{name}/' if name else '/'
        ports = _StationPorts(
            index, self.create_publisher(JointState, f'{prefix}joint_states', 10),
            self.create_publisher(GripperState, f'{prefix}gripper/state', 10))
        ports.action = ActionServer(
            self, FollowJointTrajectory, prefix + CONTROLLER_ACTION,
            functools.partial(self._execute, index),
            goal_callback=functools.partial(self._on_goal, index),
            cancel_callback=lambda _goal: CancelResponse.ACCEPT, callback_group=group,
            result_timeout=int(ACTION_RESULT_TIMEOUT_S))
        self.create_service(CommandGripper, prefix + GRIPPER_SERVICE,
                            functools.partial(self._on_gripper_command, index),
                            callback_group=group)
        self.create_service(Trigger, prefix + PUSH_SERVICE,
                            functools.partial(self._on_push, index), callback_group=group)
        return ports

    # -- the loop ------------------------------------------------------------------------------

    def _run(self) -> None:
        try:
            self._loop()
        except RCLError:
            if self.context.ok():
                raise
            # rclpy shut down under the loop (Ctrl-C, end of trial): nothing left to publish.

    def _loop(self) -> None:
        world, s = self._world, self._settings
        rates = RateSchedule({'clock': s.clock_rate_hz, 'joints': s.joint_states_rate_hz,
                              'gripper': s.gripper_state_rate_hz,
                              'truth': s.ground_truth_rate_hz})
        wall0, sim0 = time.monotonic(), world.t_s
        grippers = [(ports.queue, station.gripper)
                    for ports, station in zip(self._stations, world.stations)]
        pacer = self._pacer
        batch_s = STEPS_PER_BATCH * world.config.time_step_s
        while not self._stop.is_set():
            if pacer.enabled:
                waited = self._await_pace(world.t_s + batch_s)
                if waited > 0.0:  # the wall schedule starts again from here
                    wall0, sim0 = time.monotonic(), world.t_s
            with self._lock:
                for _ in range(STEPS_PER_BATCH):
                    for queue, gripper in grippers:  # the step from t runs with them
                        queue.apply_due(gripper, world.t_s)
                    events = world.step()
                    t = world.t_s
                    for event in events:
                        self._event_pub.publish(conv.sim_event_msg(event))
                    for name in rates.due(t):
                        self._publish(name, t)
                    if world.camera_due():
                        frame = world.render()
                        # the depth first: the perception node meets each colour frame with
                        # the depth image that came before it
                        self._depth_pub.publish(conv.depth_msg(frame))
                        self._image_pub.publish(conv.image_msg(frame))
                        self._info_pub.publish(conv.camera_info_msg(world.camera.intrinsics,
                                                                    frame.stamp_s))
            if s.real_time_factor > 0.0:
                ahead = wall0 + (t - sim0) / s.real_time_factor - time.monotonic()
                if ahead > 0.0:
                    self._stop.wait(ahead)
            else:
                time.sleep(0)  # hand the GIL to the callback threads

    def _await_pace(self, t_s: float) -> float:
        """Wait until every paced node has come within the bound of ``t_s``; the wall s waited."""
        start = time.monotonic()
        with self._pace_lock:
            ready = self._pacer.may_advance_to(t_s, start)
        if ready:
            return 0.0
        while not self._stop.is_set():
            self._stop.wait(_PACE_POLL_S)
            with self._pace_lock:
                if self._pacer.may_advance_to(t_s, time.monotonic()):
                    break
        waited = time.monotonic() - start
        with self._pace_lock:
            self._pacer.waited(waited, t_s)
        return waited

    def _on_pace(self, msg: Header) -> None:
        with self._pace_lock:
            self._pacer.report(msg.frame_id, conv.time_to_s(msg.stamp), time.monotonic())

    def _publish_diagnostics(self) -> None:
        """The pacing figures (when paced) and the robot-cell contacts on ``/diagnostics``
        (the metrics node puts them in the report)."""
        statuses = []
        if self._pacer.enabled:
            with self._pace_lock:
                values, valid = self._pacer.to_values(), self._pacer.valid
            statuses.append(DiagnosticStatus(
                level=DiagnosticStatus.OK if valid else DiagnosticStatus.ERROR,
                name=SIM_PACING, hardware_id=NODE_NAME,
                message='paced' if valid else 'a paced node fell silent',
                values=[KeyValue(key=k, value=v) for k, v in values.items()]))
        contacts = ContactSummary.of(self._world.cell_contacts)
        touched = DiagnosticStatus(
            level=DiagnosticStatus.ERROR if contacts.count else DiagnosticStatus.OK,
            name=SIM_CONTACTS, hardware_id=NODE_NAME,
            message=f'the robot touched the cell {contacts.count} times' if contacts.count
            else 'no contact',
            values=[KeyValue(key=k, value=v) for k, v in contacts.to_values().items()])
        array = DiagnosticArray(status=[*statuses, touched])
        array.header.stamp = conv.s_to_time(self._world.t_s)
        self._diagnostics_pub.publish(array)

    def _publish(self, name: str, t: float) -> None:
        world = self._world
        if name == 'clock':
            self._clock_pub.publish(conv.clock_msg(t))
        elif name == 'joints':
            for ports in self._stations:
                ports.joints.publish(conv.joint_state_msg(world.joint_state(ports.index)))
        elif name == 'gripper':
            for ports, station in zip(self._stations, world.stations):
                ports.gripper.publish(conv.gripper_state_msg(station.gripper.state(), t))
        elif name == 'truth' and self._detection_pub is not None:
            view = world.camera.belt_x_range_m()
            new = [d for d in ground_truth_detections(t, world.object_snapshots(), view)
                   if d.object_id not in self._reported]
            if new:
                self._reported.update(d.object_id for d in new)
                self._detection_pub.publish(conv.detection_array_msg(
                    t, new, world.config.belt.speed_mps))

    # -- action and service --------------------------------------------------------------------

    def _on_goal(self, index: int, goal_msg: FollowJointTrajectory.Goal) -> GoalResponse:
        """The controller takes the goal here, before the acceptance goes out, as JTC adopts a
        goal in its goal callbacks: goals reach it in the order they were accepted. (The
        execute callbacks run in parallel threads, in any order: a client that sends the next
        segment once the previous one is accepted would otherwise see them swapped.)"""
        with self._lock:
            handle = self._submit(index, goal_msg)
        if handle.status is GoalStatus.REJECTED:
            self._submitted.pop(id(goal_msg), None)
            self._goals_rejected += 1
            reason = handle.result.error_string if handle.result is not None else ''
            self.get_logger().error(f'trajectory goal rejected ({self._goals_rejected} so '
                                    f'far): {reason}')
            return GoalResponse.REJECT
        for warning in handle.warnings:
            self.get_logger().error(warning)
        return GoalResponse.ACCEPT

    def _submit(self, index: int, goal_msg: FollowJointTrajectory.Goal) -> GoalHandle:
        world = self._world
        goal = conv.trajectory_goal_from_msg(goal_msg)
        handle = self._submitted[id(goal_msg)] = world.stations[index].controller.submit(
            goal, world.t_s, world.joint_state(index).positions)
        late_s = world.t_s - goal.start_time_s if goal.start_time_s > 0.0 else 0.0
        if late_s > 0.0:  # a stamped goal after its start: the controller catches up (jumps)
            self.get_logger().debug(f'trajectory goal arrived {1e3 * late_s:.1f} ms after its '
                                    'stamp')
        return handle

    def _execute(self, index: int,
                 goal_handle: ServerGoalHandle) -> FollowJointTrajectory.Result:
        world = self._world
        controller = world.stations[index].controller
        with self._lock:
            if id(goal_handle.request) not in self._submitted:  # (the goal callback does it)
                self._submit(index, goal_handle.request)
            handle = self._submitted.pop(id(goal_handle.request))
        result = FollowJointTrajectory.Result()
        last_feedback = 0.0
        while handle.status is GoalStatus.ACTIVE and rclpy.ok() and not self._stop.is_set():
            if goal_handle.is_cancel_requested:
                with self._lock:
                    controller.cancel(handle, world.joint_state(index).positions)
                break
            now = time.monotonic()
            if handle.feedback is not None and now - last_feedback >= _FEEDBACK_PERIOD_S:
                last_feedback = now
                goal_handle.publish_feedback(conv.feedback_msg(handle.feedback,
                                                               controller.joint_names))
            time.sleep(_POLL_S)
        try:
            if handle.result is None:  # shutting down
                result.error_code, result.error_string = -1, 'sim shutting down'
                goal_handle.abort()
                return result
            result.error_code = int(handle.result.error_code)
            result.error_string = handle.result.error_string
            if handle.status is GoalStatus.SUCCEEDED:
                goal_handle.succeed()
            elif handle.status is GoalStatus.CANCELED:
                goal_handle.canceled()
            else:
                goal_handle.abort()
        except RCLError:
            # rclpy shut down under the goal (end of trial): nobody is listening any more.
            if self.context.ok():
                raise
        return result

    def _on_gripper_command(self, index: int, request: CommandGripper.Request,
                            response: CommandGripper.Response) -> CommandGripper.Response:
        world = self._world
        with self._lock:
            gripper = world.stations[index].gripper
            try:
                command = conv.gripper_command_from_msg(request.command, gripper.kind,
                                                        gripper.model.grip_pressure_pa)
                taken = self._stations[index].queue.submit(
                    gripper, command, conv.time_to_s(request.execute_at), world.t_s,
                    clear=request.clear_queued)
                response.success, response.queued = True, taken.queued
                response.message = taken.message
            except GripperCommandError as exc:
                response.success, response.message = False, str(exc)
            response.state = conv.gripper_state_msg(gripper.state(), world.t_s)
        return response

    def _on_push(self, index: int, _request: Trigger.Request,
                 response: Trigger.Response) -> Trigger.Response:
        s, world = self._settings, self._world
        n = len(world.stations[index].controller.joint_names)
        offset = (list(s.disturbance_offset) + [0.0] * n)[:n]
        with self._lock:
            world.disturb(offset, s.disturbance_duration_s, station=index)
        response.success = True
        response.message = f'pushed by {offset} for {s.disturbance_duration_s:g} s'
        return response

    def prepare_shutdown(self) -> None:
        """(``run_node``, on SIGINT/SIGTERM) Stop the sim loop and the trajectory goals."""
        self._stop.set()

    def destroy_node(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self._world.close()
        super().destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``raapwaste-sim``."""
    return run_node(SimNode, args, threads=6)


if __name__ == '__main__':
    sys.exit(main())
