"""The sorting tree's ports and the executor, in process, on one robot of a :class:`SimWorld`.

Each class mirrors one node's adapter on its library, with the world's calls where the node
has a message: :class:`InProcessExecutor` drives :class:`~raapwaste_executor.machine.
PlanExecution` as ``raapwaste_executor.node`` does (one goal running and one queued behind it,
:class:`~raapwaste_executor.plan_queue.PlanQueue`; segments to the sim's
controller, gripper commands timed for segment ends and queued as the sim node queues them,
applied at the step that reaches their time; stop = cancel, hold and clear the queue), and
:class:`HeadlessPorts` is the tree's :class:`~raapwaste_bt.ports.Ports` as
``raapwaste_bt.node`` implements them (plans from the :class:`Scheduler`, the way home,
release). Everything runs on the sim clock; nothing blocks.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

from raapwaste_bt.errors import HomeMotionError
from raapwaste_bt.home import home_trajectory
from raapwaste_bt.ports import ExecutionReport, GripperStatus, PickBefore, PlanReply, PlanTicket
from raapwaste_executor.config import ExecutorConfig
from raapwaste_executor.dispatch import carry_out
from raapwaste_executor.gripper import release_command
from raapwaste_executor.machine import (
    Command,
    CommandGripper,
    Finished,
    PlanExecution,
    StopMotion,
)
from raapwaste_executor.plan_queue import PlanQueue
from raapwaste_executor.records import GripperReply, JointStateSample, Outcome
from raapwaste_launch import inprocess
from raapwaste_robots.limits import RobotLimits
from raapwaste_robots.model import RobotModel
from raapwaste_robots.plans import GripperCommand, Plan
from raapwaste_scheduler.records import ManipulationPlan
from raapwaste_scheduler.scheduler import Scheduler, start_of_request
from raapwaste_sim.controller import ErrorCode, GoalHandle, GoalStatus
from raapwaste_sim.gripper import GripperCommandError
from raapwaste_sim.gripper_schedule import GripperSchedule
from raapwaste_sim.world import StationView

T = TypeVar('T')


class Ready(Generic[T]):
    """An answer that is due at ``due_s`` on the sim clock (``Pending`` of the ports)."""

    def __init__(self, value: T, clock: Callable[[], float], due_s: float = -np.inf) -> None:
        self._value = value
        self._clock = clock
        self._due_s = due_s

    def done(self) -> bool:
        return self._clock() >= self._due_s

    def result(self) -> T:
        return self._value


class _Execution:
    """One plan in the executor; the tree's ``ExecutionHandle`` on it."""

    def __init__(self, owner: InProcessExecutor, plan: Plan | None,
                 report: ExecutionReport | None = None) -> None:
        self._owner = owner
        self.plan = plan
        # As the node: the end waits for a gripper state after it (a release's answer predates
        # actuation, so it cannot say whether the piece is gone).
        self.machine = None if plan is None else PlanExecution(
            plan, owner.config, verify_held=True, limits=owner.limits)
        self.report = report
        self.controller_goal: GoalHandle | None = None
        self.controller_index = -1

    def done(self) -> bool:
        return self.report is not None

    def result(self) -> ExecutionReport:
        return self.report or ExecutionReport(Outcome.CONTROLLER_FAILED, 'not done')

    def segment(self) -> str:
        return '' if self.machine is None else self.machine.feedback().segment

    def cancel(self) -> None:
        if self.machine is not None and not self.done():
            self._owner.feed(self, self.machine.cancel())


class InProcessExecutor:
    """``raapwaste_executor.node.ExecutorNode`` without the action: the machine on the world.

    Args:
        world: The robot in the sim (its controller and gripper stand for the action and the
            service).
        config: The executor's parameters (``config/executor.yaml``).
        limits: The robot's joint limits every plan must keep (the node's ``robot``).
    """

    def __init__(self, world: StationView, config: ExecutorConfig,
                 limits: RobotLimits | None = None) -> None:
        self.world = world
        self.config = config
        self.limits = limits
        self.state: JointStateSample | None = None
        self.outcomes: dict[str, int] = {}
        self._queue: PlanQueue[_Execution] = PlanQueue(lambda e: e.machine, config.queue_depth)
        self._last_goal: GoalHandle | None = None
        self.gripper_queue = GripperSchedule()  # the sim node's queue of timed commands
        self.on_plan: Callable[[Plan], None] | None = None
        """Told each plan as its first segment goes to the controller (the timeline), as the
        node publishes it on /raapwaste/executor/plan."""

    def execute(self, plan: Plan) -> _Execution:
        """Accept a plan (as the action server: it begins at once, or waits behind the running
        one) or refuse it (the queue is full)."""
        if not self._queue.room():
            return _Execution(self, None, ExecutionReport(
                Outcome.INVALID_PLAN, 'the executor rejected the goal (busy?)'))
        execution = _Execution(self, plan)
        self._queue.offer(execution)
        self._promote()
        return execution

    def _promote(self) -> None:
        """Carry out what the queue says (begin, void), then let ended goals leave it."""
        self._queue.advance(self.world.t_s, self.state, self.feed)

    # -- events of the sim, in the order the node would see them -----------------------------

    def on_joint_state(self, state: JointStateSample) -> None:
        self.state = state
        for active in self._queue.active():
            self.feed(active, active.machine.on_joint_state(state, self.world.t_s))

    def on_gripper_state(self, object_held: bool, stamp_s: float) -> None:
        """``/gripper/state``: what the gripper holds, measured at ``stamp_s``."""
        for active in self._queue.active():
            self.feed(active, active.machine.on_gripper_state(object_held, stamp_s))

    def on_tick(self) -> None:
        for active in self._queue.active():
            self.feed(active, active.machine.tick(self.world.t_s))
        self._promote()  # a plan whose segments are all with the controller: the next begins

    def poll_controller(self) -> None:
        """After every step: apply the gripper commands due (so the next step, from ``t_s``,
        runs with them, as in the sim node), then the controller's result for the running
        segment, once it has one."""
        self.gripper_queue.apply_due(self.world.gripper, self.world.t_s)
        for active in self._queue.active():
            goal = active.controller_goal
            if goal is None or not goal.done or goal.result is None:
                continue
            active.controller_goal = None
            success = goal.status is GoalStatus.SUCCEEDED and \
                goal.result.error_code is ErrorCode.SUCCESSFUL
            message = (f'status {goal.status.value}, error_code {int(goal.result.error_code)}: '
                       f'{goal.result.error_string}')
            self.feed(active, active.machine.on_controller_result(
                active.controller_index, success, message, self.world.t_s))

    # -- carrying out the machine's commands -------------------------------------------------

    def feed(self, execution: _Execution, commands: list[Command]) -> None:
        """Carry out ``commands`` (raapwaste_executor.dispatch, as the node does); answers
        given at once feed the machine again, in order."""
        if execution.machine is not None:
            carry_out(self, execution, commands)
        if commands:
            self._promote()  # a plan ended may begin (or void) the next

    # CommandSink (raapwaste_executor.dispatch)
    def finished(self, execution: _Execution, step: Finished) -> None:
        machine = execution.machine
        assert machine is not None  # feed carries out commands of a machine only
        self.outcomes[step.outcome.name] = self.outcomes.get(step.outcome.name, 0) + 1
        execution.report = ExecutionReport(step.outcome, step.message,
                                           machine.segments_completed, machine.object_held)

    def send_gripper(self, execution: _Execution, step: CommandGripper) -> list[Command]:
        machine = execution.machine
        assert machine is not None
        reply = self.command_gripper(step.command, step.execute_at_s, step.clear_queued)
        return [] if machine.done else machine.on_gripper_result(reply, self.world.t_s, step)

    def send_segment(self, execution: _Execution, index: int) -> list[Command]:
        assert execution.plan is not None and execution.machine is not None
        world = self.world
        if index == 0 and self.on_plan is not None:
            self.on_plan(execution.plan)
        trajectory = inprocess.controller_goal(execution.plan.segments[index])
        goal = world.controller.submit(trajectory, world.t_s, world.joint_state().positions)
        self._last_goal = goal
        if goal.status is GoalStatus.REJECTED:
            # As the graph's executor hears it: rejected at goal response, with no result.
            return execution.machine.on_controller_result(
                index, False, 'controller rejected the segment', world.t_s)
        execution.controller_goal, execution.controller_index = goal, index
        # Accepted at once (the node hears it a round trip later): the next may go out.
        return execution.machine.on_controller_accepted(index, world.t_s)

    def stop_motion(self, execution: _Execution, command: StopMotion) -> None:
        world = self.world
        measured = world.joint_state().positions
        if self._last_goal is not None:
            world.controller.cancel(self._last_goal, measured)
        if command.hold_positions is not None:
            world.controller.submit(inprocess.hold_goal(
                command.joint_names, command.hold_positions, self.config.hold_time_s),
                world.t_s, measured)

    def command_gripper(self, command: GripperCommand, execute_at_s: float = 0.0,
                        clear_queued: bool = False) -> GripperReply:
        """``/gripper/command``: the common command on the sim's gripper, for ``execute_at_s``
        (0 = at once), answered at once."""
        gripper = self.world.gripper
        queued = False
        try:
            sim_command = inprocess.sim_gripper_command(command, gripper.kind,
                                                        gripper.model.grip_pressure_pa)
            taken = self.gripper_queue.submit(gripper, sim_command, execute_at_s,
                                              self.world.t_s, clear=clear_queued)
            success, message, queued = True, taken.message, taken.queued
        except GripperCommandError as err:
            success, message = False, str(err)
        return GripperReply(success, gripper.state().held_object_id >= 0, message, queued)


@dataclass
class PlannerStats:
    """What the in-process planner port did."""

    requests: int = 0
    plans: int = 0
    claims_released: int = 0
    """Objects queued again after the tree dropped their plans unsorted."""
    decision_wall_s: float = 0.0


class HeadlessPorts:
    """The tree's ports (clock, planner, executor, gripper, robot, safety) over the in-process
    cell.

    Args:
        world: The robot in the sim.
        scheduler: The scheduler library object (the GetPlan service's).
        executor: The in-process executor.
        robot: The robot model (the way home).
        home_lead_s: Start of the way home after now.
        planning_time_scale: Sim seconds a plan request takes per CPU second of the decision
            (0: instantly; 1: as a graph running at real-time factor 1).
    """

    def __init__(self, world: StationView, scheduler: Scheduler, executor: InProcessExecutor,
                 robot: RobotModel, home_lead_s: float,
                 planning_time_scale: float) -> None:
        self.world = world
        self.scheduler = scheduler
        self.executor_core = executor
        self.robot_model = robot
        self.kind = robot.gripper.kind
        self.home_lead_s = home_lead_s
        self.planning_time_scale = planning_time_scale
        self.stats = PlannerStats()
        self.joint_names = tuple(robot.joint_names)
        self.latest_state: JointStateSample | None = None
        self.latest_gripper: GripperStatus | None = None

    # Clock, RobotState, Gripper.status: the latest samples, updated by the trial's loop.
    def now_s(self) -> float:
        return self.world.t_s

    def joint_state(self) -> JointStateSample | None:
        return self.latest_state

    def status(self) -> GripperStatus | None:
        return self.latest_gripper

    # SafetyState
    def protective_stop(self) -> str | None:
        return None  # the in-process cell has no stop topic or service to latch one

    # PlanRequester
    def request(self, start_state: JointStateSample, start_time_s: float,
                exclude_object_ids: tuple[int, ...], pick_before: PickBefore = (),
                release_object_ids: tuple[int, ...] = ()) -> Ready[PlanReply]:
        """``GetPlan``: the scheduler decides now; the answer is due after the decision's CPU
        time times ``planning_time_scale`` of sim time (as the paced graph charges it)."""
        self.stats.requests += 1
        t0, cpu0 = time.perf_counter(), time.thread_time()
        self.stats.claims_released += self.scheduler.release(release_object_ids)
        reply = self._decide(start_state, start_time_s, exclude_object_ids, dict(pick_before))
        cpu_s = time.thread_time() - cpu0
        self.stats.decision_wall_s += time.perf_counter() - t0
        return Ready(reply, self.now_s, self.now_s() + self.planning_time_scale * cpu_s)

    def _decide(self, start_state: JointStateSample, start_time_s: float,
                exclude: tuple[int, ...], pick_before: dict[int, float]) -> PlanReply:
        start = start_of_request(self.joint_names, start_state.names, start_state.positions,
                                 start_time_s, self.now_s())
        if isinstance(start, str):
            return PlanReply(None, start)
        q, t_s = start
        try:
            result = self.scheduler.decide(q, t_s, exclude=exclude, pick_before=pick_before)
        except Exception as err:  # noqa: BLE001 - as the node: a bug must not end the trial
            return PlanReply(None, f'internal error: {err!r}')
        if not isinstance(result, ManipulationPlan):
            return PlanReply(None, result.reason)
        self.stats.plans += 1
        return PlanReply(inprocess.ticket(result))

    # PlanExecutor
    def execute(self, plan: PlanTicket) -> _Execution:
        return self.executor_core.execute(plan.payload)

    def go_home(self, start_state: JointStateSample) -> _Execution:
        robot = self.robot_model
        try:
            trajectory = home_trajectory(start_state, self.joint_names, robot.home,
                                         robot.limits)
        except HomeMotionError as err:
            return _Execution(self.executor_core, None,
                              ExecutionReport(Outcome.INVALID_PLAN, str(err)))
        return self.executor_core.execute(inprocess.single_segment_plan(
            'home', trajectory, self.now_s() + self.home_lead_s))

    # Gripper.release
    def release(self) -> Ready[bool]:
        reply = self.executor_core.command_gripper(
            release_command(self.kind, self.robot_model.gripper.opening_max_m))
        return Ready(reply.success, self.now_s)
