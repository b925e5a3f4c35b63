"""The metrics node turns ground-truth events into live metrics and a final report."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from tests.ros_helpers import NodeProcess
from tests.trial_reports import assert_every_piece_accounted

pytestmark = pytest.mark.graph


def test_report_written_and_node_exits_at_trial_end(ros_domain: int, rclpy_context: Any,
                                                    tmp_path: Path) -> None:
    import rclpy
    from builtin_interfaces.msg import Time
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from raapwaste_msgs.msg import DetectedObject, DetectedObjectArray, SimEvent, SortingMetrics

    node = NodeProcess(
        [sys.executable, '-m', 'raapwaste_sim.metrics_node', '--ros-args',
         '-p', 'use_sim_time:=true', '-p', 'duration_s:=5.0', '-p', f'report_dir:={tmp_path}',
         '-p', 'publish_period_s:=0.1', '-p', 'robot:=ur5e'], 'metrics', tmp_path)
    peer = Node('metrics_test_peer')
    qos = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
    clock = peer.create_publisher(Clock, '/clock', 10)
    events = peer.create_publisher(SimEvent, '/raapwaste/sim/events', qos)
    detections = peer.create_publisher(DetectedObjectArray, '/raapwaste/detections', qos)
    live: list[SortingMetrics] = []
    peer.create_subscription(SortingMetrics, '/raapwaste/metrics', live.append, 10)
    deadline = time.monotonic() + 30
    def matched() -> bool:
        return (events.get_subscription_count() > 0 and detections.get_subscription_count() > 0
                and clock.get_subscription_count() > 0)

    while not matched() and time.monotonic() < deadline:
        rclpy.spin_once(peer, timeout_sec=0.05)
    # A writer sees the match before the reader's side is complete; give discovery a moment.
    settle = time.monotonic() + 1.0
    while time.monotonic() < settle:
        rclpy.spin_once(peer, timeout_sec=0.05)
    # What no sim said: an unknown code, a piece never spawned, a detection of nothing; and,
    # below, a second spawn. Each topic keeps its order, so the last message of each is one
    # the live metrics show, and the trial ends only once they do.
    events.publish(SimEvent(event=99, object_id=4))
    events.publish(SimEvent(event=SimEvent.GRASPED, object_id=9, material='wood'))
    detections.publish(DetectedObjectArray(objects=[DetectedObject(id=42)]))
    for oid, material, bin_name in ((1, 'stone', 'bin_stone'), (2, 'wood', 'bin_stone')):
        events.publish(SimEvent(event=SimEvent.SPAWNED, object_id=oid, material=material))
        events.publish(SimEvent(event=SimEvent.GRASPED, object_id=oid, material=material))
        events.publish(SimEvent(event=SimEvent.PLACED, object_id=oid, material=material,
                                bin=bin_name))
        detections.publish(DetectedObjectArray(objects=[DetectedObject(id=oid)]))
    events.publish(SimEvent(event=SimEvent.SPAWNED, object_id=1, material='stone'))
    events.publish(SimEvent(event=SimEvent.SPAWNED, object_id=3, material='plastic'))
    events.publish(SimEvent(event=SimEvent.MISSED, object_id=3, material='plastic'))


    def heard_all() -> bool:
        return any(m.total.spawned == 3 and m.total.approached == 3 and m.total.detected == 2
                   for m in live)

    # The clock stays short of the trial's end until the node has heard every message: a
    # reliable reader that matched late gets its first samples only at the writer's next
    # heartbeat, which can be after a trial that ended at once. It keeps moving, slowly (0.2 s
    # of sim time per wall s, up to 4.9 s), so the node's sim-time timer goes on publishing
    # live metrics however late the last samples come; a clock held still would stop it.
    # Each phase has its own deadline: on a loaded machine discovery alone can take most of one.
    start = time.monotonic()
    deadline = start + 30
    while not heard_all() and time.monotonic() < deadline:
        t_s = min(0.1 + 0.2 * (time.monotonic() - start), 4.9)
        clock.publish(Clock(clock=Time(sec=int(t_s), nanosec=int((t_s % 1) * 1e9))))
        rclpy.spin_once(peer, timeout_sec=0.01)
    assert heard_all(), (live[-1].total if live else 'no live metrics', node.output())
    t_s = 5.0
    deadline = time.monotonic() + 30
    while node.alive() and time.monotonic() < deadline:
        clock.publish(Clock(clock=Time(sec=int(t_s), nanosec=int((t_s % 1) * 1e9))))
        t_s += 0.05
        rclpy.spin_once(peer, timeout_sec=0.01)
    assert node.stop() == 0, node.output()
    report = json.loads((tmp_path / 'report.json').read_text())
    assert report['counts']['placed_correct'] == 1
    assert report['counts']['placed_wrong'] == 1
    assert report['counts']['approached'] == 3 and report['counts']['grasped'] == 2
    assert report['metrics']['sorting_ratio_pct'] == pytest.approx(100.0)
    assert report['metrics']['grasping_success_pct'] == pytest.approx(200 / 3)
    assert report['rejected'] == {'SimEvent of an unknown code': 1,
                                  'event of a piece never spawned': 1,
                                  'second SPAWNED of a piece': 1,
                                  'detection of a piece never spawned': 1}
    assert report['counts']['spawned'] == 3 and report['counts']['on_belt_at_end'] == 1
    assert_every_piece_accounted(report, clean=False)
    assert report['trial']['robot'] == 'ur5e'
    assert any(m.total.placed_correct == 1 for m in live), live[-1:]
    peer.destroy_node()
