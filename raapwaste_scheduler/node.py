"""``raapwaste-scheduler``: the GetPlan service over the scheduler library, a thin adapter."""

from __future__ import annotations

import sys
import threading
import time
from collections import Counter
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter

from raapwaste_msgs.msg import GraspCandidateArray
from raapwaste_msgs.srv import GetPlan
from raapwaste_robots.collision import CollisionWorld
from raapwaste_robots.loader import available_robots, load_cell, load_robot
from raapwaste_robots.model import RobotConfigError
from raapwaste_robots.selection import SELECTION_PARAMS
from raapwaste_runtime.node_main import ConfigurationError, run_node
from raapwaste_runtime.pace_report import PaceReporter
from raapwaste_runtime.parameters import ParamSpec, check_value, declare_parameters
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.conversions import (
    diagnostics_msg,
    exclusions,
    grasp_from_msg,
    no_plan_response,
    pick_deadlines,
    plan_msg,
    releases,
    start_from_request,
)
from raapwaste_scheduler.errors import SchedulerConfigError
from raapwaste_scheduler.parameters import parameter_specs
from raapwaste_scheduler.queue import PushOutcome
from raapwaste_scheduler.records import ManipulationPlan
from raapwaste_scheduler.scheduler import Scheduler

GRASPS_TOPIC = 'raapwaste/grasps'
PLAN_SERVICE = 'raapwaste/get_plan'
ROBOTS = available_robots()

NODE_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec('robot', 'ur5e', 'Robot model (config/robots/<robot>.yaml).', choices=ROBOTS,
              read_only=True),
    ParamSpec('gripper', 'vacuum', 'Gripper mounted on the robot (config/robots/grippers.yaml).',
              choices=('vacuum', 'finger'), read_only=True),
    *SELECTION_PARAMS,
    ParamSpec('diagnostics_period_s', 1.0, 'Period of /diagnostics, s (node clock).', 0.05,
              60.0, read_only=True),
    ParamSpec('station.offset_m', 0.0, 'In a line of robots, how far downstream of where its '
              'cell file puts it the robot stands, m along the belt: the grasps, in the '
              "belt's frame, are moved into the robot's by this (0: a robot alone).", 0.0, 100.0,
              read_only=True),
    ParamSpec('planning_time_scale', 1.0, 'Sim s a CPU s of planning takes when the sim is '
              'paced (lock-step): 1 = as long as the planner computed, whatever the real-time '
              'factor and the load of the machine.',
              0.0, 100.0, read_only=True),
)


class SchedulerNode(Node):
    """Keeps the queue Q of grasp candidates and answers plan requests.

    Node name: ``raapwaste_scheduler``.

    Names are relative: in a line, each robot's stack has its own (``/robot1/...``).

    Subscription: ``raapwaste/grasps`` (GraspCandidateArray): every candidate is queued (an
    update of an object replaces its grasp), moved by ``station.offset_m`` into the robot's
    frame in a line; unusable ones are counted and logged.
    Service: ``raapwaste/get_plan`` (GetPlan): the active rule's plan for the robot at rest at
    ``start_state`` from ``start_time`` (zero: now), skipping ``exclude_object_ids_csv``, and
    for the objects of ``pick_before_object_ids`` with a grasp before their time only, after
    queuing the objects of ``release_object_ids`` again (plans the caller dropped); a bad
    request, an empty queue or no feasible candidate is answered with ``has_plan`` false,
    ``failed_stage`` and a reason, never an exception. The chosen object is claimed: later
    updates of it are ignored.
    Publisher: ``/diagnostics`` (DiagnosticArray): queue size, the last decision's candidates
    evaluated, latency and failures by stage, counters; every ``diagnostics_period_s`` and
    after each decision.
    Parameters: ``robot`` ('ur5e' | 'delta' | 'gantry'), ``gripper`` ('vacuum' | 'finger'),
    ``diagnostics_period_s`` and every field of
    :class:`~raapwaste_scheduler.config.SchedulerConfig` (``config/scheduler.yaml``; ranges in
    ``raapwaste_scheduler.config.RANGES``). Only ``rule`` changes at run time; an unknown rule
    is refused by the set-parameters callback.

    Threads: the service runs in its own mutually exclusive group (one decision at a time), the
    subscription and the timer in others, so on a MultiThreadedExecutor grasps keep arriving
    while a decision runs (the queue is thread-safe).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('raapwaste_scheduler', **kwargs)
        specs = parameter_specs() + NODE_PARAMS
        values = declare_parameters(self, specs)
        self._specs = {spec.name: spec for spec in specs}
        library = {k: v for k, v in values.items()
                   if k not in {spec.name for spec in NODE_PARAMS}}
        try:
            config = SchedulerConfig.from_parameters(library)
            robot = load_robot(values['robot'], values['gripper'], cell=values['cell'],
                               motion_profile=values['motion_profile'])
            cell = load_cell(name=values['cell'])
            world = CollisionWorld(cell, robot)
            self.scheduler = Scheduler(robot, world, config,
                                       collision_factory=lambda: CollisionWorld(cell, robot),
                                       cell=cell)
        except (SchedulerConfigError, RobotConfigError) as err:
            raise ConfigurationError(str(err)) from err
        self._kind = robot.gripper.kind
        self._offset_m = float(values['station.offset_m'])
        self._counters: Counter[str] = Counter()
        self._failures: Counter[str] = Counter()
        self._lock = threading.Lock()  # counters: written by the three groups
        self._pace = PaceReporter(self, values['planning_time_scale'])
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_subscription(GraspCandidateArray, GRASPS_TOPIC, self._on_grasps, 50,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        self.create_service(GetPlan, PLAN_SERVICE, self._on_get_plan,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(float(values['diagnostics_period_s']), self._publish_diagnostics,
                          callback_group=MutuallyExclusiveCallbackGroup())
        self.get_logger().info(
            f'scheduling for {robot.name} ({robot.gripper.name}), rule {config.rule}, '
            f'k {config.projection_count} x {config.projection_step_s} s')

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _count(self, key: str, n: int = 1) -> None:
        with self._lock:
            self._counters[key] += n

    # --- parameters ------------------------------------------------------------------------

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Validate every change (read-only ones are refused by rclpy); switch the rule."""
        for param in params:
            spec = self._specs.get(param.name)
            if spec is None:
                continue  # use_sim_time and the like
            try:
                check_value(spec, param.value)
            except ConfigurationError as err:
                return SetParametersResult(successful=False, reason=str(err))
        for param in params:
            if param.name == 'rule':
                self.scheduler.set_rule(param.value)  # checked above: a registered name
                self.get_logger().info(f'rule switched to {param.value}')
        return SetParametersResult(successful=True)

    # --- grasps ----------------------------------------------------------------------------

    def _on_grasps(self, msg: GraspCandidateArray) -> None:
        for candidate_msg in msg.candidates:
            grasp = grasp_from_msg(candidate_msg)
            if isinstance(grasp, str):
                self._rejected(grasp)
                continue
            if grasp.gripper_kind is not self._kind:
                self._rejected(f'object {grasp.object_id}: a {grasp.gripper_kind.value} grasp '
                               f'for a {self._kind.value} gripper')
                continue
            result = self.scheduler.push(grasp.in_station_frame(self._offset_m))
            if result.outcome is PushOutcome.REJECTED:
                self._rejected(result.reason)
            else:
                self._count(f'grasps_{result.outcome.value}')

    def _rejected(self, reason: str) -> None:
        self._count('grasps_rejected')
        self.get_logger().debug(f'grasp rejected: {reason}')

    # --- plans -----------------------------------------------------------------------------

    def _on_get_plan(self, request: GetPlan.Request,
                     response: GetPlan.Response) -> GetPlan.Response:
        t0 = time.perf_counter()
        try:
            with self._pace.busy():
                answer = self._decide(request)
        except Exception as err:  # noqa: BLE001 - a bug must not take the service down
            self.get_logger().error(f'decision failed: {err!r}')
            answer = no_plan_response(f'internal error: {err!r}', 0.0)
        answer.decision_latency_s = time.perf_counter() - t0
        self._count('plans' if answer.has_plan else 'no_plans')
        self._publish_diagnostics()
        return answer

    def _decide(self, request: GetPlan.Request) -> GetPlan.Response:
        robot = self.scheduler.robot
        # first: the caller has let those plans go, whatever else the request holds
        self._count('claims_released', self.scheduler.release(releases(request)))
        start = start_from_request(request, robot.joint_names, self._now_s())
        exclude = exclusions(request.exclude_object_ids_csv)
        deadlines = pick_deadlines(request)
        if isinstance(start, str) or isinstance(exclude, str) or isinstance(deadlines, str):
            reason = next(r for r in (start, exclude, deadlines) if isinstance(r, str))
            self._count('bad_requests')
            return no_plan_response(str(reason), 0.0)
        q, t_s = start
        result = self.scheduler.decide(q, t_s, exclude=exclude, pick_before=deadlines)
        stats = self.scheduler.last_stats
        if stats is not None:
            with self._lock:
                self._failures.update({s.value: n for s, n in stats.failures_by_stage.items()})
        if not isinstance(result, ManipulationPlan):
            return no_plan_response(result, 0.0)
        return GetPlan.Response(has_plan=True, plan=plan_msg(result, self._now_s()))

    def _publish_diagnostics(self) -> None:
        with self._lock:
            counters, failures = Counter(self._counters), Counter(self._failures)
        self._diagnostics.publish(diagnostics_msg(
            'raapwaste_scheduler', self._now_s(), len(self.scheduler.queue),
            self.scheduler.last_stats, failures, counters))

    def destroy_node(self) -> None:
        self.scheduler.close()
        super().destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    """Run the scheduler node until shutdown."""
    return run_node(SchedulerNode, args, threads=4)


if __name__ == '__main__':
    sys.exit(main())
