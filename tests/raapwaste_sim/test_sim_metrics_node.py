"""The metrics node: counts ground-truth events on sim time, writes the report at the end."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from raapwaste_msgs.msg import DetectedObject, DetectedObjectArray, SimEvent, SortingMetrics  # noqa: E402
from raapwaste_sim import conversions as conv  # noqa: E402
from tests.ros_helpers import spinning  # noqa: E402


def event(t: float, code: int, oid: int, material: str, bin_name: str = '') -> SimEvent:
    return SimEvent(header=conv.header(t), event=code, object_id=oid, material=material,
                    bin=bin_name)


def test_report_is_written_when_the_trial_time_is_over(
        rclpy_context: object, tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    from raapwaste_sim.metrics_node import MetricsNode

    metrics = MetricsNode(parameter_overrides=[
        Parameter('duration_s', Parameter.Type.DOUBLE, 60.0),
        Parameter('report_dir', Parameter.Type.STRING, str(tmp_path)),
        Parameter('progress_period_s', Parameter.Type.DOUBLE, 20.0)])
    feeder = Node('metrics_test_feeder')
    clock = feeder.create_publisher(Clock, '/clock', 10)
    events = feeder.create_publisher(SimEvent, '/raapwaste/sim/events', QoSProfile(depth=1000))
    detections = feeder.create_publisher(DetectedObjectArray, '/raapwaste/detections', 10)
    live: list[SortingMetrics] = []
    feeder.create_subscription(SortingMetrics, '/raapwaste/metrics', live.append, 10)
    with spinning(metrics, feeder):
        deadline = time.monotonic() + 10.0
        while metrics.count_publishers('/raapwaste/sim/events') == 0 or (
                feeder.count_subscribers('/raapwaste/sim/events') == 0):
            assert time.monotonic() < deadline
            time.sleep(0.05)
        time.sleep(0.5)
        for msg in [event(1, SimEvent.SPAWNED, 1, 'stone'), event(2, SimEvent.SPAWNED, 2, 'wood'),
                    event(5, SimEvent.GRASPED, 1, 'stone'),
                    event(7, SimEvent.PLACED, 1, 'stone', 'bin_stone'),
                    event(9, SimEvent.MISSED, 2, 'wood'),
                    # After the trial (the sim runs on while the graph shuts down): not in it.
                    event(61, SimEvent.PLACED, 2, 'wood', 'bin_wood')]:
            events.publish(msg)
        detections.publish(DetectedObjectArray(objects=[DetectedObject(id=1),
                                                        DetectedObject(id=2)]))
        report_path = tmp_path / 'report.json'
        t = 0.0
        while not report_path.exists():
            assert time.monotonic() < deadline + 20.0
            t += 1.0
            clock.publish(conv.clock_msg(t))
            time.sleep(0.05)
        report = json.loads(report_path.read_text())
        assert report['metrics']['sorting_throughput_per_min'] == pytest.approx(1.0)
        assert report['metrics']['sorting_ratio_pct'] == pytest.approx(50.0)
        assert report['metrics']['grasping_success_pct'] == pytest.approx(50.0)
        assert report['by_material']['stone']['placed_correct'] == 1
        assert live and live[-1].total.spawned == 2
        progress = [line for line in capfd.readouterr().err.splitlines() if ' of 60 s: ' in line]
        assert len(progress) == 2, progress  # at 20 and 40 s of sim time
        assert '2 spawned, 1 sorted, 1 on the belt' in progress[-1], progress


def test_a_robot_cell_contact_the_sim_reports_fails_the_trial(rclpy_context: object,
                                                              tmp_path: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from raapwaste_runtime.diagnostic_names import SIM_CONTACTS
    from raapwaste_sim.contacts import CellContact, ContactSummary
    from raapwaste_sim.metrics_node import BAD_CONTACTS, MetricsNode

    metrics = MetricsNode(parameter_overrides=[
        Parameter('duration_s', Parameter.Type.DOUBLE, 5.0),
        Parameter('report_dir', Parameter.Type.STRING, str(tmp_path))])
    feeder = Node('metrics_contacts_feeder')
    clock = feeder.create_publisher(Clock, '/clock', 10)
    diagnostics = feeder.create_publisher(DiagnosticArray, '/diagnostics', 10)
    touched = ContactSummary.of([CellContact(2.5, 'wrist_3_link', 'bin_stone#wall_y_min', 0.004)]
                                * 3)

    def status(values: dict[str, str]) -> DiagnosticArray:
        return DiagnosticArray(status=[DiagnosticStatus(
            name=SIM_CONTACTS, values=[KeyValue(key=k, value=v) for k, v in values.items()])])

    with spinning(metrics, feeder):
        report_path = tmp_path / 'report.json'
        deadline = time.monotonic() + 20.0
        t = 0.0
        diagnostics.publish(status({'count': 'x', 'contact_0': 'no;fields'}))  # never a crash
        while not report_path.exists():
            assert time.monotonic() < deadline
            diagnostics.publish(status(touched.to_values()))  # the sim's latest word, repeated
            t += 0.5
            clock.publish(conv.clock_msg(t))
            time.sleep(0.05)
        report = json.loads(report_path.read_text())
        assert report['robot_cell_contacts'] == touched.to_dict()
        assert report['robot_cell_contacts']['count'] == 3 and not report['valid']
        assert report['rejected'][BAD_CONTACTS] >= 1


def test_a_contact_summary_survives_the_diagnostics_round_trip() -> None:
    from raapwaste_sim.contacts import FIRST_CONTACTS_KEPT, CellContact, ContactSummary

    contacts = [CellContact(0.1 * i, f'link_{i}', 'belt_frame', 1e-3 * i) for i in range(30)]
    summary = ContactSummary.of(contacts)
    assert summary.count == 30 and len(summary.first) == FIRST_CONTACTS_KEPT
    assert ContactSummary.from_values(summary.to_values()) == summary
    assert ContactSummary.from_values({}) == ContactSummary()
