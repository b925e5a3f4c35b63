"""raapwaste-metrics: ST, SR and GS of a trial from ground truth, live and as a JSON report."""

from __future__ import annotations

import functools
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
from raapwaste_robots.line import (
    line_material_bins,
    line_members,
    station_name,
    station_values,
)
from raapwaste_robots.loader import load_robot
from raapwaste_robots.materials import SORTED_MATERIALS
from raapwaste_robots.model import RobotConfigError, RobotModel
from raapwaste_robots.selection import LINE_SELECTION_PARAMS
from raapwaste_runtime.diagnostic_names import (
    EXECUTOR_STOP,
    LINE_CLAIMS,
    PLAN_NAME,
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
    ParamSpec('robot', '', 'Robot of the trial (recorded in the report); a line of robots joins '
              'several by commas, upstream first, and the report gets a `line` section.',
              read_only=True),
    ParamSpec('gripper', '', 'Gripper of the trial (recorded in the report).', read_only=True),
    ParamSpec('rule', '', 'Scheduling rule of the trial (recorded in the report).',
              read_only=True),
    ParamSpec('placement_rate_per_min', 0.0, 'PR of the trial (recorded in the report).', 0.0,
              600.0, read_only=True),
    ParamSpec('seed', 0, 'Seed of the trial (recorded in the report).', 0, 2**31 - 1,
              read_only=True),
    ParamSpec('config_dir', '', "config/ directory (the cell's material_bins); '' = the "
              "repository's.", read_only=True),
    *LINE_SELECTION_PARAMS,
    ParamSpec('line.station_spacing_m', 2.0, "In a line of robots, the sim's spacing of the "
              'robots along the belt, m (for their pickable windows in the timeline).', 0.5, 20.0,
              read_only=True),
    ParamSpec('line.silence_s', 5.0, "In a line of robots, a robot whose tree's status is not "
              'heard for this long (sim s) is reported as failed.', 0.5, 600.0, read_only=True),
)


class MetricsNode(Node):
    """Node ``raapwaste_metrics`` (runs on sim time).

    Subscriptions: ``/raapwaste/sim/events`` (SimEvent, reliable, depth 1000),
    ``/raapwaste/detections`` (DetectedObjectArray), ``/raapwaste/executor/plan``
    (ManipulationPlan: the timeline's segments), ``/diagnostics`` (the sim's pacing and
    contacts, each executor's late plans).
    A line of robots (``robot: delta,ur5e``): each robot's plans on
    ``/robot<k>/raapwaste/executor/plan``, every robot's bins right for its materials, and the
    report's ``line`` section (:meth:`~raapwaste_sim.metrics.MetricsAccumulator.line_entry`):
    each robot's figures by ground truth, its claiming as its tree reports it on
    ``/diagnostics``, and ``failures``: the robots whose tree fell silent (for
    ``line.silence_s``), and when.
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
        robots = list(line_members(v['robot'])) if v['robot'] else []
        self._robots = robots
        self._names = [station_name(k, len(robots)) or robot for k, robot in enumerate(robots)]
        try:
            cells = [load_cell(Path(v['config_dir']) if v['config_dir'] else None, name=name)
                     for name in station_values(v['cell'], max(len(robots), 1), 'cell')]
        except (RobotConfigError, ValueError) as exc:
            raise ConfigurationError(f'cell: {exc}') from exc
        cell = cells[0]
        right = line_material_bins(cells)
        self._acc = MetricsAccumulator({m: right[m.value] for m in SORTED_MATERIALS})
        self._spacing_m = float(v['line.station_spacing_m'])
        self._silence_s = float(v['line.silence_s'])
        self._claims: dict[str, dict[str, str]] = {}  # robot → its claiming's last status
        self._heard_s: dict[str, float] = {}  # robot → when its tree was last heard (sim s)
        self._late_by_executor: dict[str, int] = {}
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
        self._timeline = TimelineRecorder(self._names)
        self._belt_speed_mps = cell.belt_speed_mps
        for name in self._names or ['']:
            topic = f'/{name}/{PLAN_NAME}' if self.line else f'/{PLAN_NAME}'
            self.create_subscription(ManipulationPlan, topic,
                                     functools.partial(self._on_plan, name or 'robot'), 10)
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

    @property
    def line(self) -> bool:
        return len(self._robots) > 1

    def _on_plan(self, robot: str, msg: ManipulationPlan) -> None:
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
                try:
                    late = int(values.get('outcome_late', '0') or 0)
                except ValueError:
                    late = 0
                self._late_by_executor[status.hardware_id] = late
            elif status.name.startswith('raapwaste_sorting_controller: '):
                robot = status.hardware_id.partition('/')[0]
                self._heard_s[robot] = self._now_s()
                if status.name == LINE_CLAIMS:
                    self._claims[robot] = values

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
        pacing = None if self._pacing is None else {
            **self._pacing, 'late_plans': sum(self._late_by_executor.values())}
        line = self._line_entry() if self.line else None
        if pacing is not None and line is not None and line['failures']:
            pacing = _without_failed(pacing, [f['robot'] for f in line['failures']])
        self._timeline.add_sample(self._duration_s, report.st_per_min, report.sr_percent)
        document = report_document(report, self._trial, unknown, pacing, self._speed,
                                   self._timeline.document(
                                       self._duration_s, self._belt_speed_mps,
                                       self._robot_models(),
                                       {name: k * self._spacing_m
                                        for k, name in enumerate(self._names)}),
                                   contacts=self._contacts)
        if line is not None:
            document['line'] = line
        partial.write_text(json.dumps(document, indent=2, sort_keys=True))
        if self._contacts.count:
            self.get_logger().error(f'trial FAILED: the robot touched the cell '
                                    f'{self._contacts.count} times (first: '
                                    f'{self._contacts.first[:1]})')
        elif not document['valid']:
            self.get_logger().error(f'trial NOT VALID: the graph did not keep pace ({pacing})')
        partial.replace(path)
        self.get_logger().info(f'report written to {path}')


    def _line_entry(self) -> dict[str, object]:
        """The report's ``line``: each robot's figures, its claiming as its tree said last,
        and the robots that fell silent."""
        robots: dict[str, dict[str, object]] = {}
        for k, (name, robot) in enumerate(zip(self._names, self._robots)):
            values = self._claims.get(name, {})
            robots[name] = {
                'robot': robot, 'offset_m': k * self._spacing_m,
                'claims': _prefixed_counts(values, 'book.'),
                'claiming': _prefixed_counts(values, 'plans.')}
        entry = self._acc.line_entry(robots, self._duration_s)
        end_s = self._now_s() if self._duration_s <= 0 else min(self._now_s(), self._duration_s)
        entry['failures'] = [
            {'robot': name, 't_s': self._heard_s.get(name, 0.0)} for name in self._names
            if end_s - self._heard_s.get(name, 0.0) > self._silence_s]
        return entry

    def _robot_models(self) -> dict[str, RobotModel]:
        """The trial's robots (for the pieces' pickable windows); none if one cannot load."""
        try:
            grippers = station_values(str(self._trial['gripper']) or 'vacuum',
                                      len(self._robots), 'gripper')
            return {name: load_robot(robot, gripper)
                    for name, robot, gripper in zip(self._names, self._robots, grippers)}
        except (RobotConfigError, OSError, ValueError) as exc:
            self.get_logger().warning(f'no pickable windows in the timeline: robot '
                                      f'{self._trial["robot"]!r} did not load ({exc})')
            return {}


def _without_failed(pacing: dict[str, object], robots: Sequence[str]) -> dict[str, object]:
    """The pacing's validity without the nodes of the robots that failed: their silence is the
    failure the report's ``line`` states, not a node the clock ran ahead of."""
    nodes = pacing.get('nodes')
    if not isinstance(nodes, dict):
        return pacing
    failed = tuple(f'{robot}/' for robot in robots)
    live = [node for name, node in nodes.items() if not str(name).startswith(failed)]
    valid = not any(isinstance(node, dict) and node.get('silent') for node in live)
    return {**pacing, 'valid': valid, 'failed_robots': list(robots)}


def _prefixed_counts(values: dict[str, str], prefix: str) -> dict[str, int]:
    """The integer values under ``prefix`` (a malformed one counts 0)."""
    out = {}
    for key, value in values.items():
        if key.startswith(prefix):
            try:
                out[key[len(prefix):]] = int(value)
            except ValueError:
                out[key[len(prefix):]] = 0
    return out


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``raapwaste-metrics``."""
    return run_node(MetricsNode, args)


if __name__ == '__main__':
    sys.exit(main())
