"""A trial in pictures: the timeline and ST/SR PNGs from a report, and `raapwaste report` from a
run folder and from a recorded bag."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image
from rclpy.serialization import serialize_message

from raapwaste_bags import BagWriter
from raapwaste_launch.cli import main as cli_main
from raapwaste_launch.report_plots import METRICS_PNG, TIMELINE_PNG, draw_report, pack_lanes
from raapwaste_msgs.msg import ManipulationPlan, PlanSegment, SortingMetrics
from raapwaste_robots.materials import Material
from raapwaste_runtime.diagnostic_names import PLAN_TOPIC
from raapwaste_runtime.stamps import s_to_time
from raapwaste_sim import conversions as conv
from raapwaste_sim.events import EventKind, SimEvent
from raapwaste_sim.timeline import SegmentSpan, TimelineRecorder


def _story() -> TimelineRecorder:
    """Three pieces: one sorted (after a miss), one lost off the belt, one still riding."""
    recorder = TimelineRecorder(['ur5e'])
    for t, kind, oid, bin_name in ((1.0, EventKind.SPAWNED, 1, ''),
                                   (3.0, EventKind.SPAWNED, 2, ''),
                                   (7.0, EventKind.MISSED, 1, ''),
                                   (7.6, EventKind.GRASPED, 1, ''),
                                   (10.2, EventKind.PLACED, 1, 'bin_stone'),
                                   (20.0, EventKind.LEFT_BELT, 2, ''),
                                   (25.0, EventKind.SPAWNED, 3, '')):
        recorder.add_event(SimEvent(t, kind, oid, Material.STONE, (-2.0, 0.0, 0.03), bin_name))
    for name, start, end in (('approach', 5.0, 6.5), ('tracking', 6.5, 7.0),
                             ('retreat', 7.0, 7.8), ('pre_place', 7.8, 9.5),
                             ('place_approach', 9.5, 10.0), ('place_retreat', 10.0, 10.3)):
        recorder.add_segment('ur5e', SegmentSpan(name, start, end, 1))
    for t in range(1, 31):
        recorder.add_sample(float(t), 6.0 if t > 10 else 0.0, 50.0 if t > 10 else 0.0)
    return recorder


def _report() -> dict[str, object]:
    from raapwaste_robots.loader import load_robot

    timeline = _story().document(30.0, 0.35, {'ur5e': load_robot('ur5e')})
    return {'timeline': timeline, 'trial': {'robot': 'ur5e', 'gripper': 'vacuum', 'rule': 'spt',
                                            'placement_rate_per_min': 20.0, 'seed': 1},
            'metrics': {'sorting_throughput_per_min': 2.0, 'sorting_ratio_pct': 50.0,
                        'grasping_success_pct': 50.0}}


def _is_drawn(path: Path) -> None:
    image = np.asarray(Image.open(path).convert('L'))
    assert image.shape[0] > 200 and image.shape[1] > 600
    assert (image < 128).mean() > 0.005  # not a blank page


def test_pieces_share_lanes_only_when_their_spans_do_not_overlap() -> None:
    assert pack_lanes([(0.0, 3.0), (1.0, 4.0), (3.5, 6.0), (4.5, 7.0)]) == [0, 1, 0, 1]
    assert pack_lanes([]) == []


def test_a_report_with_a_timeline_gets_both_pictures(tmp_path: Path) -> None:
    paths = draw_report(_report(), tmp_path)
    assert paths == [tmp_path / TIMELINE_PNG, tmp_path / METRICS_PNG]
    for path in paths:
        _is_drawn(path)
    assert draw_report({'metrics': {}}, tmp_path / 'old') == []


def test_raapwaste_report_redraws_a_run_folder(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / 'report.json').write_text(json.dumps(_report()))
    assert cli_main(['report', str(tmp_path)]) == 0
    _is_drawn(tmp_path / TIMELINE_PNG)
    assert str(tmp_path / METRICS_PNG) in capsys.readouterr().out
    (tmp_path / 'old').mkdir()
    (tmp_path / 'old' / 'report.json').write_text(json.dumps({'metrics': {}}))
    assert cli_main(['report', str(tmp_path / 'old')]) == 1
    assert cli_main(['report', str(tmp_path / 'missing')]) == 2


def test_raapwaste_report_rebuilds_the_timeline_from_a_bag(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    with BagWriter(bag) as writer:
        writer.add_topic('/raapwaste/sim/events', 'raapwaste_msgs/msg/SimEvent')
        writer.add_topic(PLAN_TOPIC, 'raapwaste_msgs/msg/ManipulationPlan')
        writer.add_topic('/raapwaste/metrics', 'raapwaste_msgs/msg/SortingMetrics')
        for t, kind, oid in ((1.0, EventKind.SPAWNED, 1), (7.6, EventKind.GRASPED, 1),
                             (10.2, EventKind.PLACED, 1)):
            event = SimEvent(t, kind, oid, Material.WOOD, (-2.0, 0.0, 0.03), 'bin_wood')
            writer.write('/raapwaste/sim/events', int(t * 1e9),
                         serialize_message(conv.sim_event_msg(event)))
        plan = ManipulationPlan(object_id=1)
        segment = PlanSegment(name='approach')
        segment.trajectory.header.stamp = s_to_time(5.0)
        segment.trajectory.points = [conv.JointTrajectoryPoint()]
        segment.trajectory.points[0].time_from_start.sec = 2
        plan.segments = [segment]
        writer.write(PLAN_TOPIC, int(5e9), serialize_message(plan))
        for t in (5.0, 12.0):
            writer.write('/raapwaste/metrics', int(t * 1e9), serialize_message(
                SortingMetrics(elapsed_s=t, sorting_throughput_per_min=5.0,
                               sorting_ratio_pct=100.0)))
    assert cli_main(['report', str(bag), '--robot', 'ur5e']) == 0
    _is_drawn(bag / TIMELINE_PNG)
    _is_drawn(bag / METRICS_PNG)
    from raapwaste_launch.report_cli import report_from_bag

    report = report_from_bag(bag, 'ur5e', 'vacuum')
    timeline = report['timeline']
    assert [p['end'] for p in timeline['pieces']] == ['placed']
    assert timeline['robots'][0]['segments'] == [
        {'name': 'approach', 'start_t_s': 5.0, 'end_t_s': 7.0, 'object_id': 1}]
    assert [s['t_s'] for s in timeline['samples']] == [5.0, 12.0]
