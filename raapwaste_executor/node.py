"""``raapwaste-executor``: the ExecutePlan action server, a thin adapter on PlanExecution.

Safety note: the protective stop here is a supervisory, software stop for the sorting logic.
Real safety — emergency stop, protective stop, speed and separation monitoring — belongs to the
certified robot controller and its safety functions; this node never replaces them.
"""

from __future__ import annotations

import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy._rclpy_pybind11 import RCLError
from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from raapwaste_executor.config import PARAMS, ExecutorConfig, robot_limits
from raapwaste_executor.conversions import (
    feedback_msg,
    gripper_command_to_msg,
    hold_trajectory,
    joint_state_from_msg,
    plan_from_msg,
    result_msg,
)
from raapwaste_executor.dispatch import carry_out
from raapwaste_executor.errors import InvalidPlanError
from raapwaste_executor.machine import Command, Finished, PlanExecution, StopMotion
from raapwaste_executor.machine import CommandGripper as GripperStep
from raapwaste_executor.plan_queue import PlanQueue
from raapwaste_executor.records import GripperReply, JointStateSample, Outcome
from raapwaste_executor.stop import ProtectiveStopLatch
from raapwaste_executor.tracking import RealTimeFactor, RoundTrips, is_standstill
from raapwaste_msgs.action import ExecutePlan, FollowJointTrajectory
from raapwaste_msgs.msg import GripperState, ManipulationPlan
from raapwaste_msgs.srv import CommandGripper
from raapwaste_robots.plans import GripperCommand
from raapwaste_runtime.diagnostic_names import EXECUTOR_STOP, PLAN_NAME, qualified_name
from raapwaste_runtime.node_main import ACTION_RESULT_TIMEOUT_S, run_node
from raapwaste_runtime.pace_report import PaceReporter
from raapwaste_runtime.parameters import declare_parameters
from raapwaste_runtime.stamps import s_to_time, time_to_s

# Relative names: in a line each robot's stack has its own (/robot1/...).
CONTROLLER_ACTION = 'joint_trajectory_controller/follow_joint_trajectory'
EXECUTE_ACTION = 'raapwaste/execute_plan'
GRIPPER_SERVICE = 'gripper/command'
STOP_NAME = 'raapwaste/protective_stop'
RESET_SERVICE = 'raapwaste/reset_protective_stop'
POLL_PERIOD_S = 0.02
"""Wall-clock period the action thread checks for cancel; every deadline is in node time."""
FEEDBACK_PERIOD_S = 0.1


class ServiceGripper:
    """The common gripper interface over the ``/gripper/command`` service."""

    def __init__(self, node: Node, callback_group: Any) -> None:
        self._client = node.create_client(CommandGripper, GRIPPER_SERVICE,
                                          callback_group=callback_group)

    def available(self) -> bool:
        return bool(self._client.service_is_ready())

    def command(self, command: GripperCommand, on_done: Callable[[GripperReply], None],
                execute_at_s: float = 0.0, clear_queued: bool = False) -> None:
        """Send ``command`` for ``execute_at_s`` (sim time, 0 = at once), ``clear_queued``
        dropping the queued ones first."""
        if not self._client.service_is_ready():
            on_done(GripperReply(False, message=f'{GRIPPER_SERVICE} not available'))
            return
        future = self._client.call_async(CommandGripper.Request(
            command=gripper_command_to_msg(command), execute_at=s_to_time(execute_at_s),
            clear_queued=clear_queued))

        def done(f: Any) -> None:
            response = f.result()
            if response is None:
                on_done(GripperReply(False, message=f'{GRIPPER_SERVICE} call failed'))
            else:
                on_done(GripperReply(response.success, response.state.object_held,
                                     response.message, response.queued))
        future.add_done_callback(done)


class _Active:
    """The goal being executed and what the node keeps for it."""

    def __init__(self, execution: PlanExecution, plan_msg: Any) -> None:
        self.execution = execution
        self.plan_msg = plan_msg
        self.finished = threading.Event()
        self.controller_goal: Any = None
        self.sent_s: dict[int, float] = {}  # when each segment's goal went out


class ExecutorNode(Node):
    """Executes ManipulationPlans: waits, forwards, grips, monitors, stops.

    Node name: ``raapwaste_executor``. Its names are relative (written here at the root): in a
    line, each robot's executor has its own (``/robot1/raapwaste/execute_plan``).

    Action server: ``/raapwaste/execute_plan`` (ExecutePlan): one goal runs, and ``queue_depth``
    (0 or 1) more may wait behind it (``raapwaste_executor.plan_queue``: the next pipelined plan
    begins once the running one's segments are all with the controller, or is void when that one
    fails); a goal beyond is rejected. Honours cancel. Every accepted goal ends with an outcome
    code.
    Action client: ``/joint_trajectory_controller/follow_joint_trajectory``
    (FollowJointTrajectory): each segment's trajectory is sent unchanged; a stop cancels the goal
    and sends a one-point hold at the measured position.
    Service client: ``/gripper/command`` (CommandGripper), for the plan start and segment
    ends, timed (``execute_at``) and sent ``segment_send_lead_s`` ahead; a stop clears what a
    plan queued (see ``raapwaste_executor.machine``).
    Subscriptions: ``/joint_states`` (JointState, tracking; compared with the desired state at
    each message's stamp), ``/gripper/state`` (GripperState: the result's ``object_held`` is
    the first state stamped after the plan's end, as a command's answer predates actuation),
    ``/raapwaste/protective_stop`` (Bool, true = stop).
    Services: ``/raapwaste/protective_stop`` and ``/raapwaste/reset_protective_stop`` (Trigger).
    Publisher: ``/diagnostics`` (DiagnosticArray): the latch, standstill, outcome counts.
    Publisher: ``/raapwaste/executor/plan`` (ManipulationPlan): each plan as it begins (its
    first segment sent), for the trial's timeline and the live view.
    Parameters: see ``raapwaste_executor.config.PARAMS`` (``config/executor.yaml``).

    The protective stop is a software latch; real safety belongs to the certified robot
    controller.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('raapwaste_executor', **kwargs)
        values = declare_parameters(self, PARAMS)
        self.config = ExecutorConfig.from_values(values)
        self._limits = robot_limits(values)
        if self._limits is None:
            self.get_logger().warning("parameter robot is '': plans are not checked against "
                                      'any joint limits')
        self._pace = PaceReporter(self)  # the sim waits for it (lock-step pacing)
        self._lock = threading.RLock()
        self._latch = ProtectiveStopLatch()
        self._queue: PlanQueue[_Active] = PlanQueue(lambda a: a.execution,
                                                    self.config.queue_depth)
        self._reserved = 0  # goals accepted whose action thread has not queued them yet
        self._closing = threading.Event()  # the process is stopping: goals end now
        self._state: JointStateSample | None = None
        self._outcomes: dict[str, int] = {}
        self._last_controller_goal: Any = None
        self._rate = RealTimeFactor()
        # Sim time from sending a segment goal (a gripper command) to its acceptance (answer),
        # and the stamped goals accepted after their stamp: is segment_send_lead_s enough?
        self._goal_trips = RoundTrips()
        self._gripper_trips = RoundTrips()
        self._goals_late = 0
        # rclpy's clients are not thread-safe: every call on them happens in callbacks of one
        # mutually exclusive group; future callbacks and the action thread only post events.
        self._events: deque[Callable[[], None]] = deque()
        group = MutuallyExclusiveCallbackGroup()
        self._controller = ActionClient(self, FollowJointTrajectory, CONTROLLER_ACTION,
                                        callback_group=group)
        self._gripper = ServiceGripper(self, group)
        self._server = ActionServer(
            self, ExecutePlan, EXECUTE_ACTION, execute_callback=self._execute,
            goal_callback=self._on_goal, cancel_callback=lambda _h: CancelResponse.ACCEPT,
            result_timeout=int(ACTION_RESULT_TIMEOUT_S),
            callback_group=ReentrantCallbackGroup())
        self.create_subscription(JointState, 'joint_states', self._on_joint_state, 10,
                                 callback_group=group)
        self.create_subscription(GripperState, 'gripper/state', self._on_gripper_state, 10,
                                 callback_group=group)
        self.create_subscription(Bool, STOP_NAME, self._on_stop_topic, 10, callback_group=group)
        # Answers posted from other threads are carried out at once (not at the next tick):
        # every hop between a segment's end and the next goal is time the tool stands still.
        self._wake = self.create_guard_condition(self._drain, callback_group=group)
        self.create_service(Trigger, STOP_NAME, self._on_stop_service, callback_group=group)
        self.create_service(Trigger, RESET_SERVICE, self._on_reset, callback_group=group)
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # The plan whose first segment goes out now: the trial's timeline, the live view.
        self._plan_pub = self.create_publisher(ManipulationPlan, PLAN_NAME, 10)
        self.create_timer(1.0 / self.config.monitor_rate_hz, self._on_tick, callback_group=group)
        self.create_timer(self.config.diagnostics_period_s, self._publish_diagnostics,
                          callback_group=group)

    def prepare_shutdown(self) -> None:
        """(``run_node``, on SIGINT/SIGTERM) End the goals under way: their threads return."""
        self._closing.set()

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # --- the action ---------------------------------------------------------------------

    def _on_goal(self, _request: Any) -> GoalResponse:
        with self._lock:
            if self._queue.room() - self._reserved <= 0:
                self.get_logger().warning(
                    'goal rejected: a plan is executing' +
                    (' and another waits behind it' if self._queue.depth else ''))
                return GoalResponse.REJECT
            self._reserved += 1  # from acceptance until the action thread queues it
        return GoalResponse.ACCEPT

    def _execute(self, goal_handle: Any) -> ExecutePlan.Result:
        reserved = True
        try:
            with self._lock:
                if self._latch.latched:
                    return self._end(goal_handle, Outcome.PROTECTIVELY_STOPPED,
                                     f'protective stop latched ({self._latch.reason}); '
                                     'reset first')
                try:
                    plan = plan_from_msg(goal_handle.request.plan)
                except InvalidPlanError as err:
                    return self._end(goal_handle, Outcome.INVALID_PLAN, str(err))
            self._await_first_joint_state()
            with self._lock:
                active = _Active(PlanExecution(plan, self.config, verify_held=True,
                                               limits=self._limits),
                                 goal_handle.request.plan)
                self._reserved -= 1
                reserved = False
                taken = self._queue.offer(active)
                assert taken, "room was reserved at the goal's acceptance"
            return self._execute_queued(goal_handle, active)
        finally:
            if reserved:
                with self._lock:
                    self._reserved -= 1

    def _execute_queued(self, goal_handle: Any, active: _Active) -> ExecutePlan.Result:
        """Wait for ``active`` (begun by the queue, now or behind the running plan) to end."""
        self._post(self._promote)
        next_feedback = 0.0
        cancel_posted = False
        while not active.finished.wait(POLL_PERIOD_S):
            if self._closing.is_set() or not rclpy.ok(context=self.context):
                with self._lock:  # nothing will carry out commands any more: just end
                    active.execution.cancel('executor shutting down')
                break
            if goal_handle.is_cancel_requested and not cancel_posted:
                cancel_posted = True
                self._post(lambda: self._feed(active, lambda e: e.cancel()))
            elif time.monotonic() >= next_feedback:
                next_feedback = time.monotonic() + FEEDBACK_PERIOD_S
                goal_handle.publish_feedback(feedback_msg(active.execution.feedback()))
        execution = active.execution
        # Only a Finished command sets `finished`; the fallback covers a shutdown mid-way.
        outcome = execution.outcome if execution.outcome is not None else Outcome.CANCELLED
        return self._end(goal_handle, outcome, execution.message, execution)

    def _await_first_joint_state(self) -> None:
        """Right after start-up the first /joint_states may still be on its way: wait a little."""
        deadline_s = self._now_s() + self.config.joint_state_wait_s
        wall_deadline = time.monotonic() + 10.0 * self.config.joint_state_wait_s + 1.0
        while self._state is None and self._now_s() < deadline_s and \
                time.monotonic() < wall_deadline and rclpy.ok(context=self.context) and \
                not self._closing.is_set():
            time.sleep(POLL_PERIOD_S)

    def _post(self, event: Callable[[], None]) -> None:
        """Queue ``event`` for the monitor group (deque appends are thread-safe) and wake it."""
        self._events.append(event)
        self._wake.trigger()

    def _drain(self) -> None:
        """Run the queued events; only called from the monitor group's callbacks."""
        while self._events:
            self._events.popleft()()

    def _end(self, goal_handle: Any, outcome: Outcome, message: str,
             execution: PlanExecution | None = None) -> ExecutePlan.Result:
        self._outcomes[outcome.name] = self._outcomes.get(outcome.name, 0) + 1
        try:
            if outcome is Outcome.SUCCEEDED:
                goal_handle.succeed()
            elif outcome is Outcome.CANCELLED and goal_handle.is_cancel_requested:
                goal_handle.canceled()
            else:
                goal_handle.abort()
        except RCLError:
            if self.context.ok():
                raise
            return result_msg(outcome, message, execution)  # shutting down: nobody listens
        # One call site per severity: rclpy refuses a call site whose severity changes.
        text = f'plan ended {outcome.name}: {message}'
        if outcome is Outcome.SUCCEEDED:
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)
        return result_msg(outcome, message, execution)

    # --- carrying out the machine's commands (under the lock) ---------------------------

    def _run(self, active: _Active, commands: Sequence[Command]) -> None:
        carry_out(self, active, commands)

    # CommandSink (raapwaste_executor.dispatch), under the lock
    def finished(self, active: _Active, step: Finished) -> None:
        active.finished.set()

    def stop_motion(self, active: _Active, step: StopMotion) -> None:
        self._stop_motion(step.joint_names, step.hold_positions, step.reason)

    def _feed(self, active: _Active, event: Callable[[PlanExecution], list[Command]]) -> None:
        """Feed an event to ``active`` if its execution has not ended; then, if it did
        something, see to the queue (a plan ended may begin or void the next; every tick
        looks too, for a plan whose segments are now all with the controller)."""
        with self._lock:
            if not active.execution.done:
                commands = event(active.execution)
                self._run(active, commands)
                if commands:
                    self._promote()

    def _promote(self) -> None:
        """Carry out what the queue says (begin, void); ended goals then leave it."""
        with self._lock:
            refuse = f'latched ({self._latch.reason}); reset first' \
                if self._latch.latched else ''
            self._queue.advance(self._now_s(), self._state, self._run, refuse)

    def send_segment(self, active: _Active, index: int) -> list[Command]:
        if not self._controller.server_is_ready():
            return active.execution.on_controller_result(
                index, False, f'{CONTROLLER_ACTION} not available', self._now_s())
        # The segment's trajectory goes to the controller exactly as the planner made it.
        goal = FollowJointTrajectory.Goal(trajectory=active.plan_msg.segments[index].trajectory)
        active.sent_s[index] = self._now_s()
        if index == 0:
            self._plan_pub.publish(active.plan_msg)
        future = self._controller.send_goal_async(goal)
        future.add_done_callback(lambda f: self._post(
            lambda: self._on_goal_response(active, index, f)))
        return []  # its acceptance comes back through _on_goal_response

    def send_gripper(self, active: _Active, step: GripperStep) -> list[Command]:
        sent_s = self._now_s()
        self._gripper.command(step.command, lambda reply: self._post(
            lambda: self._on_gripper_reply(active, reply, sent_s, step)),
            step.execute_at_s, step.clear_queued)
        return []  # its reply comes back through _on_gripper_reply

    def _on_goal_response(self, active: _Active, index: int, future: Any) -> None:
        handle = future.result()
        if handle is None or not handle.accepted:
            self._feed(active, lambda e: e.on_controller_result(
                index, False, 'controller rejected the segment', self._now_s()))
            return
        with self._lock:
            active.controller_goal = handle
            self._last_controller_goal = handle
            if active.execution.done:  # stopped while the goal was in flight
                handle.cancel_goal_async()
                return
            now_s = self._now_s()
            self._goal_trips.add(now_s - active.sent_s.get(index, now_s))
            stamp_s = active.execution.plan.segments[index].trajectory.start_time_s
            self._goals_late += int(0.0 < stamp_s < now_s)
            # The controller runs the segment from acceptance: time and track from there; the
            # next segment, which waited for this acceptance, may go out.
            self._feed(active, lambda e: e.on_controller_accepted(index, now_s))
        handle.get_result_async().add_done_callback(lambda f: self._post(
            lambda: self._on_controller_result(active, index, f)))

    def _on_gripper_reply(self, active: _Active, reply: GripperReply, sent_s: float,
                          step: GripperStep) -> None:
        now_s = self._now_s()
        self._gripper_trips.add(now_s - sent_s)
        self._feed(active, lambda e: e.on_gripper_result(reply, now_s, step))

    def _on_controller_result(self, active: _Active, index: int, future: Any) -> None:
        wrapped = future.result()
        success = (wrapped is not None and wrapped.status == GoalStatus.STATUS_SUCCEEDED
                   and wrapped.result.error_code == FollowJointTrajectory.Result.SUCCESSFUL)
        message = 'no result' if wrapped is None else (
            f'status {wrapped.status}, error_code {wrapped.result.error_code}: '
            f'{wrapped.result.error_string}')
        self._feed(active, lambda e: e.on_controller_result(index, success, message,
                                                            self._now_s()))

    def _stop_motion(self, joint_names: tuple[str, ...], positions: tuple[float, ...] | None,
                     reason: str) -> None:
        """Cancel the controller goal and hold the measured position, at once."""
        if self._last_controller_goal is not None:
            self._last_controller_goal.cancel_goal_async()
        if positions is not None and self._controller.server_is_ready():
            self._controller.send_goal_async(FollowJointTrajectory.Goal(
                trajectory=hold_trajectory(joint_names, positions, self.config.hold_time_s)))
        self.get_logger().warning(f'robot stopped: {reason}')

    # --- inputs -------------------------------------------------------------------------

    def _on_joint_state(self, msg: JointState) -> None:
        self._drain()
        now_s = self._now_s()
        state = joint_state_from_msg(msg, now_s)
        with self._lock:
            first = self._state is None
            self._state = state
            for active in self._queue.active():
                self._feed(active, lambda e: e.on_joint_state(state, now_s))
        if first:
            self._publish_diagnostics()  # readiness: the robot's state is known

    def _on_gripper_state(self, msg: GripperState) -> None:
        self._drain()
        stamp_s = time_to_s(msg.header.stamp) or self._now_s()
        with self._lock:
            for active in self._queue.active():
                self._feed(active, lambda e: e.on_gripper_state(bool(msg.object_held), stamp_s))

    def _on_tick(self) -> None:
        self._drain()
        now_s = self._now_s()
        factor = self._rate.update(now_s, time.monotonic())
        with self._lock:
            # The graph's round trips are wall time: in sim time they grow with the factor (a
            # state or a result arrives that much later).
            latency_s = self.config.tracking_latency_wall_s * factor
            for active in self._queue.active():
                active.execution.time_slack_s = max(self.config.tracking_time_slack_s,
                                                    latency_s)
                active.execution.result_latency_s = latency_s
                self._feed(active, lambda e: e.tick(now_s))
            self._promote()

    def _protective_stop(self, reason: str) -> bool:
        with self._lock:
            newly = self._latch.trigger(reason, self._now_s())
            running = self._queue.active()
            for active in running:
                self._feed(active, lambda e: e.protective_stop(reason))
            if not running and newly and self._state is not None:
                self._stop_motion(self._state.names, self._state.positions,
                                  f'protective stop: {reason}')
        if newly:
            self.get_logger().error(f'protective stop latched: {reason}')
            self._publish_diagnostics()
        return newly

    def _on_stop_topic(self, msg: Bool) -> None:
        if msg.data:
            self._protective_stop(f'{STOP_NAME} topic')

    def _on_stop_service(self, _request: Any, response: Trigger.Response) -> Trigger.Response:
        newly = self._protective_stop(f'{STOP_NAME} service')
        response.success = True
        response.message = 'protective stop latched' if newly else 'already latched'
        return response

    def _on_reset(self, _request: Any, response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            was = self._latch.reset()
        response.success = True
        response.message = 'protective stop reset' if was else 'no protective stop was latched'
        self.get_logger().info(response.message)
        self._publish_diagnostics()
        return response

    def _publish_diagnostics(self) -> None:
        with self._lock:
            running = self._queue.active()
            latch, state, active = self._latch, self._state, running[0] if running else None
            standstill = None if state is None else is_standstill(
                state, self.config.standstill_speed_rps)
            values = {
                'protective_stop_latched': str(latch.latched),
                'protective_stop_reason': latch.reason,
                'protective_stop_since_s': f'{latch.since_s:.3f}' if latch.latched else '',
                'protective_stops': str(latch.stops),
                'resets': str(latch.resets),
                'joint_state_received': str(state is not None),
                'controller_available': str(self._controller.server_is_ready()),
                'gripper_available': str(self._gripper.available()),
                'standstill': 'unknown' if standstill is None else str(standstill),
                'executing_object_id': '' if active is None else str(
                    active.execution.plan.object_id),
                'segment_goals_accepted': str(self._goal_trips.count),
                'segment_goals_accepted_after_stamp': str(self._goals_late),
                'segment_goal_round_trip_p50_p90_max': self._goal_trips.summary(),
                'gripper_round_trip_p50_p90_max': self._gripper_trips.summary(),
                **{f'outcome_{name.lower()}': str(n) for name, n in self._outcomes.items()},
            }
        status = DiagnosticStatus(
            level=DiagnosticStatus.ERROR if latch.latched else DiagnosticStatus.OK,
            name=EXECUTOR_STOP, hardware_id=qualified_name(self.get_namespace(), self.get_name()),
            message=('PROTECTIVE STOP latched: ' + latch.reason) if latch.latched else 'ready',
            values=[KeyValue(key=k, value=v) for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics.publish(array)


def main(args: Sequence[str] | None = None) -> int:
    """Run the executor node until shutdown."""
    return run_node(ExecutorNode, args, threads=8)


if __name__ == '__main__':
    sys.exit(main())
