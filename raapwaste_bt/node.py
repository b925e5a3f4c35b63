"""``raapwaste-sorting-controller``: the sorting tree, connected to the ROS graph.

The node implements the tree's ports (``raapwaste_bt.ports``) over the scheduler's GetPlan
service, the executor's ExecutePlan action and the gripper, and ticks the tree on a timer of
the node's clock (sim time under ``use_sim_time``).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict
from typing import Any, Generic, TypeVar

import py_trees
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.action import ActionClient
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from raapwaste_bt.claiming import LineClaims
from raapwaste_bt.config import PARAMS, SortingConfig, check_claim_keep
from raapwaste_bt.conversions import (
    announcement_from_msg,
    announcement_msg,
    execution_report,
    gripper_status,
    plan_reply,
    plan_request,
    single_segment_plan,
)
from raapwaste_bt.errors import HomeMotionError
from raapwaste_bt.home import home_trajectory
from raapwaste_bt.ports import (
    ExecutionReport,
    GripperStatus,
    PickBefore,
    PlanReply,
    PlanTicket,
    Ports,
)
from raapwaste_bt.tree import create_root, snapshot
from raapwaste_executor.conversions import gripper_command_to_msg, joint_state_from_msg
from raapwaste_executor.gripper import GripperKind, release_command
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_line.claims import ClaimBook
from raapwaste_msgs.action import ExecutePlan
from raapwaste_msgs.msg import ClaimAnnouncement, GripperState
from raapwaste_msgs.srv import CommandGripper, GetPlan
from raapwaste_robots.loader import load_cell, load_robot
from raapwaste_robots.selection import SELECTION_PARAMS
from raapwaste_runtime.diagnostic_names import (
    EXECUTOR_STOP,
    LINE_CLAIMS,
    qualified_name,
)
from raapwaste_runtime.node_main import ConfigurationError, run_node
from raapwaste_runtime.pace_report import PaceReporter
from raapwaste_runtime.parameters import ParamSpec, declare_parameters

T = TypeVar('T')
CLAIMS_TOPIC = '/raapwaste/line/claims'
"""The line's one claims topic: every robot's announcements (raapwaste_msgs/ClaimAnnouncement)."""

MAX_LINE_ROBOTS = 16

NODE_PARAMS: tuple[ParamSpec, ...] = PARAMS + (
    ParamSpec('robot', 'ur5e', 'Robot model (config/robots/<robot>.yaml), for the way home.'),
    ParamSpec('gripper', 'vacuum', 'Gripper kind.', choices=('vacuum', 'finger')),
    *SELECTION_PARAMS,
    ParamSpec('snapshot_every_n_ticks', 5, 'Publish the tree snapshot every n ticks.', 1, 10000),
    ParamSpec('line.robot_id', 0, 'In a line of robots, this robot\'s place (1 = upstream): it '
              f'claims each piece on {CLAIMS_TOPIC} before it commits a plan for it; 0 = a robot '
              'alone, which claims nothing.', 0, MAX_LINE_ROBOTS, read_only=True),
    ParamSpec('line.downstream_m', 0.0, 'In a line of robots, the length of the line after this '
              "robot, m along the belt: claim_keep_s must cover a piece's ride past it.", 0.0,
              1000.0, read_only=True),
)


class Done(Generic[T]):
    """An answer known at once (e.g. the server is not there)."""

    def __init__(self, value: T) -> None:
        self._value = value

    def done(self) -> bool:
        return True

    def result(self) -> T:
        return self._value


class FuturePending(Generic[T]):
    """An rclpy future whose result is converted on the way out."""

    def __init__(self, future: Any, convert: Callable[[Any], T]) -> None:
        self._future = future
        self._convert = convert

    def done(self) -> bool:
        return bool(self._future.done())

    def result(self) -> T:
        return self._convert(self._future.result())


class ActionExecution:
    """One ExecutePlan goal in flight, seen through the tree's ExecutionHandle."""

    def __init__(self, client: ActionClient, plan_msg: Any,
                 on_done: Callable[[], None] = lambda: None) -> None:
        self._segment = ''
        self._handle: Any = None
        self._report: ExecutionReport | None = None
        self._cancel_wanted = False
        self._on_done = on_done
        future = client.send_goal_async(ExecutePlan.Goal(plan=plan_msg),
                                        feedback_callback=self._on_feedback)
        future.add_done_callback(self._on_goal_response)

    def _on_feedback(self, msg: Any) -> None:
        self._segment = msg.feedback.segment

    def _on_goal_response(self, future: Any) -> None:
        handle = future.result()
        if handle is None or not handle.accepted:
            self._report = ExecutionReport(Outcome.INVALID_PLAN,
                                           'the executor rejected the goal (busy?)')
            return
        self._handle = handle
        if self._cancel_wanted:
            handle.cancel_goal_async()
        handle.get_result_async().add_done_callback(self._on_result)

    def _on_result(self, future: Any) -> None:
        wrapped = future.result()
        self._report = execution_report(None if wrapped is None else wrapped.result)
        self._on_done()

    def done(self) -> bool:
        return self._report is not None

    def result(self) -> ExecutionReport:
        return self._report or ExecutionReport(Outcome.CONTROLLER_FAILED, 'not done')

    def segment(self) -> str:
        return self._segment

    def cancel(self) -> None:
        self._cancel_wanted = True
        if self._handle is not None:
            self._handle.cancel_goal_async()


class _Finished(Done[ExecutionReport]):
    """An ExecutionHandle that ended before it began (no server, no way home)."""

    def segment(self) -> str:
        return ''

    def cancel(self) -> None:
        pass


class SortingControllerNode(Node):
    """The behavior-tree sorting controller.

    Node name: ``raapwaste_sorting_controller``.

    Names are relative (written here at the root): in a line each robot's stack has its own
    (``/robot1/raapwaste/get_plan``).

    Service client: ``raapwaste/get_plan`` (GetPlan): plans, pipelined while one runs.
    Action client: ``raapwaste/execute_plan`` (ExecutePlan): plans and the way home.
    Service client: ``gripper/command`` (CommandGripper): release during recovery.
    Subscriptions: ``joint_states`` (JointState), ``gripper/state`` (GripperState),
    ``/diagnostics`` (its own executor's protective stop, by ``hardware_id``).
    Publishers: ``raapwaste/bt/snapshot`` (String, the tree with statuses), ``/diagnostics``.
    In a line (``line.robot_id`` > 0): publisher and subscription ``/raapwaste/line/claims``
    (ClaimAnnouncement; :mod:`raapwaste_bt.claiming` and :mod:`raapwaste_line.claims`): the
    announcement goes out at every change and every ``claim_announce_period_s`` of sim time
    (the robot's heartbeat), and a plan waits for its claim's confirmation before it goes to
    the executor.
    Parameters: ``raapwaste_bt.config.PARAMS`` plus robot, gripper, snapshot_every_n_ticks
    (``config/sorting_controller.yaml``). A release in recovery opens the fingers over their
    whole stroke (the gripper model's, ``config/robots/grippers.yaml``).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('raapwaste_sorting_controller', **kwargs)
        values = declare_parameters(self, NODE_PARAMS)
        self.config = SortingConfig.from_values(values)
        self._values = values
        self._pace = PaceReporter(self)  # the sim waits for it (lock-step pacing)
        try:
            self._robot = load_robot(values['robot'], values['gripper'], cell=values['cell'],
                                     motion_profile=values['motion_profile'])
        except Exception as err:  # the loader's errors name the file and key
            raise ConfigurationError(f'parameter robot = {values["robot"]!r}: {err}') from err
        self._kind = GripperKind(values['gripper'])
        if values['line.downstream_m'] > 0.0:
            try:
                check_claim_keep(self.config, float(values['line.downstream_m']),
                                 load_cell(name=values['cell']).belt_speed_mps)
            except ValueError as err:
                raise ConfigurationError(str(err)) from err
        self._joint_state: JointStateSample | None = None
        self._joint_msg: JointState | None = None
        self._gripper_status: GripperStatus | None = None
        self._ticks = 0
        self._logged_counts = (0, 0)
        self._logged_serial = 0
        self._was_connected = False
        self._logged_feedback = ''
        self._plan_client = self.create_client(GetPlan, 'raapwaste/get_plan')
        self._gripper_client = self.create_client(CommandGripper, 'gripper/command')
        self._execute_client = ActionClient(self, ExecutePlan, 'raapwaste/execute_plan')
        self.create_subscription(JointState, 'joint_states', self._on_joint_state, 10)
        self.create_subscription(GripperState, 'gripper/state', self._on_gripper_state, 10)
        self._snapshot_pub = self.create_publisher(String, 'raapwaste/bt/snapshot', 10)
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._stop_reason: str | None = None
        self._stop_logged: str | None = None
        self._executor_id = qualified_name(self.get_namespace(), 'raapwaste_executor')
        self._id = qualified_name(self.get_namespace(), self.get_name())
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)
        self.claims = self._line_claims(int(values['line.robot_id']))
        planner: Any = self if self.claims is None else self.claims
        self.root = create_root(Ports(self, planner, planner, self, self, self), self.config)
        self.create_timer(1.0 / self.config.tick_rate_hz, self._tick)

    def _line_claims(self, robot_id: int) -> LineClaims | None:
        """The robot's claiming in a line, over ``CLAIMS_TOPIC`` (None for a robot alone)."""
        if robot_id == 0:
            return None
        config = self.config
        book = ClaimBook(robot_id, config.claim_lapse_s, started_s=self.now_s(),
                         stale_after_s=config.claim_keep_s)
        claims = LineClaims(book, self, self, self, self._announce, await_confirmation=True,
                            commit_lead_s=config.claim_commit_lead_s)
        self._listening = False  # the book listens from the first tick on a running clock
        self._bad_announcements = 0
        self._claims_pub = self.create_publisher(ClaimAnnouncement, CLAIMS_TOPIC, 50)
        self.create_subscription(ClaimAnnouncement, CLAIMS_TOPIC, self._on_announcement, 50)
        self.create_timer(config.claim_announce_period_s, self._heartbeat)
        self.get_logger().info(f'robot {robot_id} of a line: claiming on {CLAIMS_TOPIC}')
        return claims

    def _heartbeat(self) -> None:
        """The periodic announcement, after the claims of ended plans are released and silent
        peers have lapsed."""
        if self.claims is not None:
            self.claims.poll()
            self._announce()

    def _announce(self) -> None:
        """This robot's announcement (its heartbeat, and the news of each change)."""
        if self.claims is not None:
            self._claims_pub.publish(announcement_msg(self.claims.announcement()))

    def _on_announcement(self, msg: ClaimAnnouncement) -> None:
        claims = self.claims
        if claims is None or int(msg.robot_id) == claims.book.robot_id:
            return
        announcement = announcement_from_msg(msg)
        if isinstance(announcement, str):
            self._bad_announcements += 1  # a bad input never crashes: counted and logged
            self.get_logger().warning(f'malformed claim announcement ignored: {announcement}',
                                      throttle_duration_sec=5.0)
            return
        if claims.hear(announcement):
            self._announce()  # the peer waits for the acknowledgement

    # --- ports --------------------------------------------------------------------------

    def now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def joint_state(self) -> JointStateSample | None:
        # Converted on demand: the tree reads it a few times a second, /joint_states comes
        # at 100 Hz of sim time (converting each one costs the node a sizeable CPU share).
        if self._joint_msg is not None:
            self._joint_state = joint_state_from_msg(self._joint_msg, self.now_s())
            self._joint_msg = None
        return self._joint_state

    def status(self) -> GripperStatus | None:
        return self._gripper_status

    def protective_stop(self) -> str | None:
        return self._stop_reason

    def request(self, start_state: JointStateSample, start_time_s: float,
                exclude_object_ids: tuple[int, ...], pick_before: PickBefore = (),
                release_object_ids: tuple[int, ...] = ()) -> Any:
        if not self._plan_client.service_is_ready():
            return Done(PlanReply(None, 'the scheduler (/raapwaste/get_plan) is not available'))
        return FuturePending(self._plan_client.call_async(
            plan_request(start_state, start_time_s, exclude_object_ids, pick_before,
                         release_object_ids)),
            plan_reply)

    def execute(self, plan: PlanTicket) -> Any:
        if not self._execute_client.server_is_ready():
            return _Finished(ExecutionReport(Outcome.INVALID_PLAN, 'executor not available'))
        return ActionExecution(self._execute_client, plan.payload, self._tick_now)

    def go_home(self, start_state: JointStateSample) -> Any:
        robot = self._robot
        try:
            trajectory = home_trajectory(start_state, tuple(robot.joint_names), robot.home,
                                         robot.limits)
        except HomeMotionError as err:
            return _Finished(ExecutionReport(Outcome.INVALID_PLAN, str(err)))
        plan = single_segment_plan('home', trajectory,
                                   self.now_s() + self.config.home_lead_s)
        return self.execute(PlanTicket(0, 0.0, 0.0, start_state, plan))

    def release(self) -> Any:
        if not self._gripper_client.service_is_ready():
            return Done(False)
        command = release_command(self._kind, self._robot.gripper.opening_max_m)
        return FuturePending(self._gripper_client.call_async(
            CommandGripper.Request(command=gripper_command_to_msg(command))),
            lambda response: bool(response is not None and response.success))

    # --- inputs and the tick ------------------------------------------------------------

    def _on_joint_state(self, msg: JointState) -> None:
        self._joint_msg = msg

    def _on_gripper_state(self, msg: GripperState) -> None:
        self._gripper_status = gripper_status(msg, self.now_s())

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        """The executor's protective stop, from its diagnostics (latched, and why): this
        robot's executor's (``/diagnostics`` carries every robot's in a line)."""
        for status in msg.status:
            if status.name != EXECUTOR_STOP or status.hardware_id != self._executor_id:
                continue
            values = {kv.key: kv.value for kv in status.values}
            latched = values.get('protective_stop_latched') == 'True'
            self._stop_reason = (values.get('protective_stop_reason') or 'unknown') \
                if latched else None

    def _connected(self) -> bool:
        """The tree only runs once the executor and the scheduler are there (setup)."""
        if self._execute_client.server_is_ready() and self._plan_client.service_is_ready():
            if not self._was_connected:
                self.get_logger().info('executor and scheduler found: sorting')
            self._was_connected = True
        elif self._ticks % int(5 * self.config.tick_rate_hz) == 0:
            self.get_logger().info(
                f'waiting for {self.resolve_service_name("raapwaste/execute_plan")} and '
                f'{self.resolve_service_name("raapwaste/get_plan")}')
        return self._was_connected

    def _tick_now(self) -> None:
        """An execution ended: decide at once, not at the next tick of the timer.

        The next plan is due ``handover_margin_s`` after this one's end; a tick period of
        waiting would eat into it. When the tree finished its round (the object placed), a
        second tick starts the next one, so the pipelined plan goes out now.
        """
        if not self._was_connected:
            return
        self._tick()
        if self.root.status is not py_trees.common.Status.RUNNING:
            self._tick()

    def _tick(self) -> None:
        if not self._connected():
            self._ticks += 1
            return
        if self.claims is not None and not self._listening:
            # It listens for its peers a lapse from now: the clock may have read 0 when made.
            self._listening = True
            book = self.claims.book
            book.listening_until_s = max(book.listening_until_s, self.now_s() + book.lapse_s)
        self.root.tick_once()
        self._ticks += 1
        self._log_changes()
        if self._ticks % self._values['snapshot_every_n_ticks'] == 0:
            self._snapshot_pub.publish(String(data=snapshot(self.root)))
            self._publish_diagnostics()

    def _log_changes(self) -> None:
        """One log line per sorted object and per failed attempt, with the reason."""
        board = py_trees.blackboard.Blackboard
        stats = board.get('/sorting/stats')
        counts = (stats['sorted'], stats['failed'])
        if counts != self._logged_counts:
            if counts[1] != self._logged_counts[1]:
                self.get_logger().warning(
                    f'attempt failed: {board.get("/sorting/failure")} '
                    f'({board.get("/sorting/report")})')
            else:
                self.get_logger().info(f'object sorted ({counts[0]} so far)')
            self._logged_counts = counts
        serial = board.get('/sorting/plan_serial')
        if serial != self._logged_serial:
            self._logged_serial = serial
            plan = board.get('/sorting/plan')
            self.get_logger().info(
                f'plan {serial}: object {plan.object_id}, starts in '
                f'{plan.start_time_s - self.now_s():.3f} s, lasts '
                f'{plan.end_time_s - plan.start_time_s:.2f} s '
                f'({stats["pipelined"]} pipelined so far)')
        if self._stop_reason != self._stop_logged:
            if self._stop_reason is not None:
                self.get_logger().warning(f'protective stop latched ({self._stop_reason}): no '
                                          'plans until /raapwaste/reset_protective_stop')
            else:
                self.get_logger().info('protective stop reset: sorting again')
            self._stop_logged = self._stop_reason
        tip = self.root.tip()
        feedback = f'{tip.name}: {tip.feedback_message}' if tip is not None else ''
        if feedback != self._logged_feedback:
            self.get_logger().debug(feedback)
            self._logged_feedback = feedback

    def _publish_diagnostics(self) -> None:
        board = py_trees.blackboard.Blackboard
        stats = board.get('/sorting/stats')
        values = {**{k: str(v) for k, v in stats.items()},
                  'excluded': ','.join(str(i) for i in board.get('/sorting/excluded')),
                  'last_failure': str(board.get('/sorting/failure')),
                  'tip': self.root.tip().name if self.root.tip() else ''}
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK, name='raapwaste_sorting_controller: tree',
            hardware_id=self._id,
            message=f'{self.root.status.name}; {stats["sorted"]} sorted',
            values=[KeyValue(key=k, value=v) for k, v in values.items()])
        array = DiagnosticArray(status=[status, *self._claim_statuses()])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics.publish(array)


    def _claim_statuses(self) -> list[DiagnosticStatus]:
        """The claiming's counts (a robot of a line): the metrics node puts them in the
        report's ``line``."""
        if self.claims is None:
            return []
        counts = {**{f'book.{k}': str(v) for k, v in asdict(self.claims.book.counts).items()},
                  **{f'plans.{k}': str(v) for k, v in asdict(self.claims.stats).items()},
                  'robot_id': str(self.claims.book.robot_id),
                  'peers': ','.join(str(p) for p in self.claims.book.peers),
                  'malformed_announcements': str(self._bad_announcements)}
        return [DiagnosticStatus(
            level=DiagnosticStatus.OK, name=LINE_CLAIMS,
            hardware_id=self._id,
            message=f'{len(self.claims.book.own_claims)} claims held',
            values=[KeyValue(key=k, value=v) for k, v in counts.items()])]


def main(args: Sequence[str] | None = None) -> int:
    """Run the sorting controller until shutdown."""
    # One thread: the tree, the timers and the clients' future callbacks never run at once.
    return run_node(SortingControllerNode, args, threads=1)


if __name__ == '__main__':
    sys.exit(main())
