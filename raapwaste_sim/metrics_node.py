"""raapwaste-metrics: ST, SR and GS of a trial from ground truth, live and as a JSON report."""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.task import Future

from raapwaste_msgs.msg import DetectedObjectArray, ManipulationPlan, SimEvent, SortingMetrics
from raapwaste_robots import load_cell
from raapwaste_robots.loader import load_robot
from raapwaste_robots.materials import SORTED_MATERIALS
from raapwaste_robots.model import RobotConfigError, RobotModel
from raapwaste_robots.selection import CELL_PARAM, MOTION_PROFILE_PARAM
from raapwaste_runtime.diagnostic_names import (
    EXECUTOR_STOP,
    PLAN_TOPIC,
    SIM_CONTACTS,
    SIM_PACING,
)
from raapwaste_runtime.node_main import EXIT_OK, ConfigurationError, run_node
from raapwaste_runtime.parameters import ParamSpec, declare_parameters
from raapwaste_sim import conversions as conv
from raapwaste_sim.contacts import ContactSummary
from raapwaste_sim.metrics import MetricsAccumulator, MetricsReport, report_document
from raapwaste_sim.pacing import summary_from_values
from raapwaste_sim.timeline import TimelineRecorder

_GRACE_S = 0.5
UNKNOWN_EVENT = 'SimEvent of an unknown code'
BAD_CONTACTS = 'malformed cell-contact diagnostics'

METRICS_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec('duration_s', 600.0, 'Trial length in sim seconds; at its end the report is '
              'written and the node exits (0 = run until stopped).', 0.0, 1e6, read_only=True),
    ParamSpec('report_dir', '', 'Directory of report.json; empty = write no file.',
              read_only=True),
    ParamSpec('publish_period_s', 1.0, 'Sim seconds between /raapwaste/metrics messages.',
              0.01, 100.0, read_only=True),
    ParamSpec('progress_period_s', 60.0, 'Sim seconds between progress lines in the log '
              '(0 = none).', 0.0, 1e6, read_only=True),
    ParamSpec('detector', 'ground_truth', "Who publishes /raapwaste/detections: ground_truth "
              "(ids are the sim's object ids) or perception (tracker ids).",
              choices=('ground_truth', 'perception'), read_only=True),
    ParamSpec('robot', '', 'Robot of the trial (recorded in the report).', read_only=True),
    ParamSpec('gripper', '', 'Gripper of the trial (recorded in the report).', read_only=True),
    ParamSpec('rule', '', 'Scheduling rule of the trial (recorded in the report).',
              read_only=True),
    ParamSpec('placement_rate_per_min', 0.0, 'PR of the trial (recorded in the report).', 0.0,
              600.0, read_only=True),
    ParamSpec('seed', 0, 'Seed of the trial (recorded in the report).', 0, 2**31 - 1,
              read_only=True),
    ParamSpec('config_dir', '', "config/ directory (the cell's material_bins); '' = the "
              "repository's.", read_only=True),
    CELL_PARAM,
    MOTION_PROFILE_PARAM,
)


class MetricsNode(Node):
    """Node ``raapwaste_metrics`` (runs on sim time).

    Subscriptions: ``/raapwaste/sim/events`` (SimEvent, reliable, depth 1000),
    ``/raapwaste/detections`` (DetectedObjectArray), ``/raapwaste/executor/plan``
    (ManipulationPlan: the timeline's segments).
    Publisher: ``/raapwaste/metrics`` (SortingMetrics) at ``publish_rate_hz``.
    At ``duration_s`` of sim time it writes ``<report_dir>/report.json``
    (:func:`raapwaste_sim.metrics.report_document`; an event of unknown code is rejected there
    too) and shuts down (exit 0); events stamped after ``duration_s`` are not counted.
    Parameters: ``METRICS_PARAMS``.
    """

    def __init__(self, **kwargs: object) -> None:
        super().__init__('raapwaste_metrics', **kwargs)  # type: ignore[arg-type]
        self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, True)])
        v = declare_parameters(self, METRICS_PARAMS)
        try:
            cell = load_cell(Path(v['config_dir']) if v['config_dir'] else None,
                             name=v['cell'])
        except RobotConfigError as exc:
            raise ConfigurationError(f'cell: {exc}') from exc
        bins = {m: cell.material_bins.get(m.value, m.value) for m in SORTED_MATERIALS}
        self._acc = MetricsAccumulator(bins)
        self._duration_s = float(v['duration_s'])
        self._report_dir = str(v['report_dir'])
        self._sim_ids = v['detector'] == 'ground_truth'
        self._publisher = self.create_publisher(SortingMetrics, '/raapwaste/metrics', 10)
        self.create_subscription(SimEvent, '/raapwaste/sim/events', self._on_event,
                                 QoSProfile(depth=1000))
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 50)
        self._pacing: dict[str, object] | None = None
        self._first_tick: tuple[float, float] | None = None  # (sim s, wall s)
        self._speed = math.nan  # sim s per wall s over the trial
        self._late_plans = 0
        self.create_subscription(DetectedObjectArray, '/raapwaste/detections',
                                 self._on_detections, 10)
        self.create_timer(float(v['publish_period_s']), self._on_timer)
        self._contacts = ContactSummary()  # the sim's latest word on robot-cell contacts
        self._bad_contacts = 0
        self._over = False  # the trial's time is up; the report follows after _GRACE_S
        self.done: Future = Future()  # completes with the exit code once the report is out
        self._progress_period_s = float(v['progress_period_s'])
        self._next_progress_s = self._progress_period_s
        self._unknown_events = 0
        # The timeline: the same events, the plans as the executor began them, ST and SR at
        # each publish; the pickable windows come from the robot's model when the report is made.
        self._timeline = TimelineRecorder([str(v['robot'])] if v['robot'] else [])
        self._belt_speed_mps = cell.belt_speed_mps
        self.create_subscription(ManipulationPlan, PLAN_TOPIC, self._on_plan, 10)
        self._trial = {name: v[name] for name in (
            'robot', 'gripper', 'rule', 'placement_rate_per_min', 'seed', 'duration_s',
            'detector', 'cell', 'motion_profile')}

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_event(self, msg: SimEvent) -> None:
        try:
            event = conv.sim_event_from_msg(msg)
        except KeyError:
            self._unknown_events += 1  # counted in the report: a bad input never crashes
            self.get_logger().warning(f'unknown SimEvent code {msg.event}; ignored')
            return
        # The report is over the trial's duration, as headless's: an event stamped later (the
        # sim runs on through the grace period and the graph's shutdown) is after the trial.
        if self._duration_s <= 0 or event.t_s <= self._duration_s:
            self._acc.add_event(event)
            self._timeline.add_event(event)

    def _on_plan(self, msg: ManipulationPlan) -> None:
        robot = str(self._trial['robot']) or 'robot'
        for span in conv.segment_spans_from_plan_msg(msg):
            self._timeline.add_segment(robot, span)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        """The sim's pacing figures and the executor's late plans, for the report."""
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == SIM_PACING:
                self._pacing = summary_from_values(values)
            elif status.name == SIM_CONTACTS:
                try:
                    self._contacts = ContactSummary.from_values(values)
                except ValueError as err:  # a bad input never crashes: counted and logged
                    self._bad_contacts += 1
                    self.get_logger().warning(f'malformed cell contacts ignored: {err}',
                                              throttle_duration_sec=5.0)
            elif status.name == EXECUTOR_STOP:
                self._late_plans = int(values.get('outcome_late', '0') or 0)

    def _on_detections(self, msg: DetectedObjectArray) -> None:
        for obj in msg.objects:
            self._acc.add_detection(int(obj.id), self._sim_ids)

    def _on_timer(self) -> None:
        if self._over:
            return
        t = self._now_s()
        if t > 0.0 and self._first_tick is None:
            self._first_tick = (t, time.monotonic())
        elapsed = min(t, self._duration_s) if self._duration_s > 0 else t
        report = self._acc.report(elapsed)
        self._publisher.publish(conv.metrics_msg(report, t))
        if t > 0.0:
            self._timeline.add_sample(elapsed, report.st_per_min, report.sr_percent)
        if 0.0 < self._next_progress_s <= elapsed and (
                self._duration_s <= 0 or elapsed < self._duration_s):
            self._next_progress_s += self._progress_period_s * math.ceil(
                (elapsed - self._next_progress_s + 1e-9) / self._progress_period_s)
            total = f' of {self._duration_s:.0f}' if self._duration_s > 0 else ''
            c = report.totals
            self.get_logger().info(
                f'{elapsed:.0f}{total} s: {c.spawned} spawned, {c.placed_correct} sorted, '
                f'{c.on_belt_at_end} on the belt; ST {report.st_per_min:.1f}/min, '
                f'SR {report.sr_percent:.1f} %, GS {report.gs_percent:.1f} %')
        if self._duration_s > 0 and t >= self._duration_s:
            self._over = True
            if self._first_tick is not None:
                t0, wall0 = self._first_tick
                self._speed = (t - t0) / max(time.monotonic() - wall0, 1e-9)
            # Events of the last instants may still be in flight: finish after a short grace
            # period of wall time (the sim's clock may stop once the trial is over).
            self._grace = self.create_timer(_GRACE_S, self._finish,
                                            clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def _finish(self) -> None:
        self.destroy_timer(self._grace)
        report = self._acc.report(self._duration_s)
        self._publisher.publish(conv.metrics_msg(report, self._now_s()))
        self._write(report)
        self.get_logger().info(
            f'trial over at {self._duration_s:.1f} s: ST {report.st_per_min:.2f}/min, SR '
            f'{report.sr_percent:.1f} %, GS {report.gs_percent:.1f} %')
        self.done.set_result(EXIT_OK)

    def _write(self, report: MetricsReport) -> None:
        if not self._report_dir:
            return
        path = Path(self._report_dir) / 'report.json'
        path.parent.mkdir(parents=True, exist_ok=True)
        unknown = {UNKNOWN_EVENT: self._unknown_events} if self._unknown_events else {}
        if self._bad_contacts:
            unknown[BAD_CONTACTS] = self._bad_contacts
        # Written aside and renamed, so a reader never sees half a report.
        partial = path.with_suffix('.json.partial')
        pacing = None if self._pacing is None else {**self._pacing,
                                                     'late_plans': self._late_plans}
        self._timeline.add_sample(self._duration_s, report.st_per_min, report.sr_percent)
        document = report_document(report, self._trial, unknown, pacing, self._speed,
                                   self._timeline.document(self._duration_s,
                                                           self._belt_speed_mps,
                                                           self._robot_models()),
                                   contacts=self._contacts)
        partial.write_text(json.dumps(document, indent=2, sort_keys=True))
        if self._contacts.count:
            self.get_logger().error(f'trial FAILED: the robot touched the cell '
                                    f'{self._contacts.count} times (first: '
                                    f'{self._contacts.first[:1]})')
        elif not document['valid']:
            self.get_logger().error(f'trial NOT VALID: the graph did not keep pace ({pacing})')
        partial.replace(path)
        self.get_logger().info(f'report written to {path}')


    def _robot_models(self) -> dict[str, RobotModel]:
        """The trial's robot (for the pieces' pickable windows); none if it cannot load."""
        robot, gripper = str(self._trial['robot']), str(self._trial['gripper']) or 'vacuum'
        if not robot:
            return {}
        try:
            return {robot: load_robot(robot, gripper)}
        except (RobotConfigError, OSError, ValueError) as exc:
            self.get_logger().warning(f'no pickable windows in the timeline: robot {robot!r} '
                                      f'did not load ({exc})')
            return {}


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``raapwaste-metrics``."""
    return run_node(MetricsNode, args)


if __name__ == '__main__':
    sys.exit(main())
