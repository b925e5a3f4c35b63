"""``raapwaste-metrics``: the paper's metrics, live and as the trial's final report.

Node ``raapwaste_metrics``.

Subscriptions:
    ``/raapwaste/sim/events`` (raapwaste_msgs/SimEvent): ground truth, the only source of the
        metrics' outcomes.
    ``/raapwaste/detections`` (raapwaste_msgs/DetectedObjectArray): which objects were detected.
Publishers:
    ``/raapwaste/metrics`` (raapwaste_msgs/SortingMetrics), every ``publish_period_s`` of sim time.
Parameters:
    ``duration_s`` (float, 600, s, > 0): the trial length in sim time; at its end the report is
        written and the node exits with 0, which ends a launch that marks it ``ends_launch``.
    ``report_dir`` (str, ``runs/latest``): folder of ``report.json``.
    ``publish_period_s`` (float, 1.0, s, [0.05, 60]), ``progress_period_s`` (float, 60, s).
    ``robot``, ``rule``, ``placement_rate_per_min``, ``seed``: written into the report only.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.task import Future

from raapwaste_msgs.msg import DetectedObjectArray, MaterialCounts, SimEvent, SortingMetrics
from raapwaste_robots import load_cell
from raapwaste_runtime.node_main import run_node
from raapwaste_runtime.parameters import ParamSpec, declare_parameters
from raapwaste_sim.events import EventKind
from raapwaste_sim.events import SimEvent as GroundTruthEvent
from raapwaste_sim.materials import Material
from raapwaste_sim.metrics import Counts, MetricsAccumulator, MetricsReport

PARAMS = (
    ParamSpec('duration_s', 600.0, 'Trial length in sim seconds.', min_value=0.1),
    ParamSpec('report_dir', 'runs/latest', 'Folder the final report.json goes to.'),
    ParamSpec('publish_period_s', 1.0, 'Period of /raapwaste/metrics in sim seconds.',
              min_value=0.05, max_value=60.0),
    ParamSpec('progress_period_s', 60.0, 'Period of the progress log line, sim seconds.',
              min_value=1.0),
    ParamSpec('robot', '', 'Robot of the trial (report only).'),
    ParamSpec('rule', '', 'Scheduling rule of the trial (report only).'),
    ParamSpec('placement_rate_per_min', 0.0, 'Placement rate of the trial (report only).'),
    ParamSpec('seed', 0, 'Seed of the trial (report only).'),
)
EVENT_KINDS = {
    SimEvent.SPAWNED: EventKind.SPAWNED, SimEvent.GRASPED: EventKind.GRASPED,
    SimEvent.PLACED: EventKind.PLACED, SimEvent.DROPPED: EventKind.DROPPED,
    SimEvent.LEFT_BELT: EventKind.LEFT_BELT, SimEvent.MISSED: EventKind.MISSED,
    SimEvent.RELEASED: EventKind.RELEASED,
}
MATERIALS = {m.value for m in Material}
RELIABLE = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE,
                      durability=QoSDurabilityPolicy.VOLATILE)


def event_from_msg(msg: SimEvent) -> GroundTruthEvent | None:
    """The library event of a message, or None for an unknown event code."""
    kind = EVENT_KINDS.get(msg.event)
    if kind is None:
        return None
    try:
        material: Material | None = Material(msg.material)
    except ValueError:
        material = None
    p = msg.pose.position
    t_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return GroundTruthEvent(t_s=t_s, kind=kind, object_id=int(msg.object_id), material=material,
                            position_m=(p.x, p.y, p.z), bin_name=msg.bin)


def counts_to_msg(material: str, counts: Counts) -> MaterialCounts:
    return MaterialCounts(
        material=material, spawned=counts.spawned, detected=counts.detected,
        planned=counts.placed_correct + counts.placed_wrong, approached=counts.approached,
        grasped=counts.grasped, placed_correct=counts.placed_correct,
        placed_wrong_bin=counts.placed_wrong, missed=counts.missed, dropped=counts.dropped,
        left_belt=counts.left_belt)


def report_to_msg(report: MetricsReport, placement_rate_per_min: float) -> SortingMetrics:
    return SortingMetrics(
        elapsed_s=report.duration_s, sorting_throughput_per_min=report.st_per_min,
        sorting_ratio_pct=report.sr_percent, grasping_success_pct=report.gs_percent,
        placement_rate_per_min=placement_rate_per_min,
        total=counts_to_msg('all', report.totals),
        per_material=[counts_to_msg(m, c) for m, c in sorted(report.by_material.items())])


class MetricsNode(Node):
    """Accumulates ground truth, publishes live metrics, writes the final report."""

    def __init__(self) -> None:
        super().__init__('raapwaste_metrics')
        self.config = declare_parameters(self, PARAMS)
        cell = load_cell()
        self._metrics = MetricsAccumulator(
            {Material(m): b for m, b in cell.material_bins.items() if m in MATERIALS})
        self._t0_s: float | None = None
        self._next_progress_s = self.config['progress_period_s']
        self.ignored_events = 0
        self.finished = False
        self.done = Future()
        self._publisher = self.create_publisher(SortingMetrics, '/raapwaste/metrics', 10)
        self.create_subscription(SimEvent, '/raapwaste/sim/events', self._on_event, RELIABLE)
        self.create_subscription(DetectedObjectArray, '/raapwaste/detections',
                                 self._on_detections, RELIABLE)
        self.create_timer(self.config['publish_period_s'], self._tick)

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _elapsed_s(self) -> float:
        now = self._now_s()
        if self._t0_s is None:
            self._t0_s = now
        return max(0.0, now - self._t0_s)

    def _on_event(self, msg: SimEvent) -> None:
        event = event_from_msg(msg)
        if event is None:
            self.ignored_events += 1
            self.get_logger().warning(f'ignored SimEvent with unknown code {msg.event} '
                                      f'(object {msg.object_id}); {self.ignored_events} so far')
            return
        self._metrics.add_event(event)

    def _on_detections(self, msg: DetectedObjectArray) -> None:
        for obj in msg.objects:
            self._metrics.add_detection(int(obj.id))

    def _tick(self) -> None:
        if self.finished or self._now_s() <= 0.0:
            return  # no /clock yet
        elapsed = self._elapsed_s()
        report = self._metrics.report(elapsed)
        self._publisher.publish(report_to_msg(report, self.config['placement_rate_per_min']))
        if elapsed >= self._next_progress_s:
            self._next_progress_s += self.config['progress_period_s']
            self.get_logger().info(
                f'progress: {elapsed:.0f}/{self.config["duration_s"]:.0f} s  '
                f'ST {report.st_per_min:.1f}/min  SR {report.sr_percent:.1f} %  '
                f'GS {report.gs_percent:.1f} %  placed {report.totals.placed_correct}')
        if elapsed >= self.config['duration_s']:
            self._finish(report)

    def _finish(self, report: MetricsReport) -> None:
        self.finished = True
        path = Path(self.config['report_dir']) / 'report.json'
        path.parent.mkdir(parents=True, exist_ok=True)
        trial = {k: self.config[k] for k in ('robot', 'rule', 'placement_rate_per_min', 'seed',
                                              'duration_s')}
        body: dict[str, Any] = {
            'trial': trial,
            'metrics': {
                'sorting_throughput_per_min': report.st_per_min,
                'sorting_ratio_pct': report.sr_percent,
                'grasping_success_pct': report.gs_percent,
                'elapsed_s': report.duration_s,
            },
            'counts': report.to_dict()['totals'],
            'counts_by_material': report.to_dict()['by_material'],
            'ignored_events': self.ignored_events,
        }
        path.write_text(json.dumps(body, indent=2, sort_keys=True))
        self.get_logger().info(f'trial over after {report.duration_s:.0f} s: report {path}')
        self.done.set_result(0)


def main(args: Sequence[str] | None = None) -> int:
    return run_node(MetricsNode, args)


if __name__ == '__main__':
    sys.exit(main())
