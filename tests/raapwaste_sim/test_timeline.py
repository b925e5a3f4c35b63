"""The trial's timeline: each piece's story, the robots' segments, the pickable windows."""

from __future__ import annotations

import pytest

from raapwaste_robots.loader import load_robot
from raapwaste_robots.materials import Material
from raapwaste_robots.plans import Plan, Segment, Trajectory, TrajectoryPoint
from raapwaste_sim.events import EventKind, SimEvent
from raapwaste_sim.metrics import MetricsAccumulator, report_document
from raapwaste_sim.timeline import TimelineRecorder, pickable_window


def _event(t: float, kind: EventKind, oid: int, x: float = -2.0, bin_name: str = '') -> SimEvent:
    return SimEvent(t, kind, oid, Material.STONE, (x, 0.0, 0.03), bin_name)


def _plan(start: float) -> Plan:
    def segment(name: str, offset: float, duration: float) -> Segment:
        points = (TrajectoryPoint(0.0, (0.0,)), TrajectoryPoint(duration, (0.1,)))
        return Segment(name, offset, Trajectory(('j',), points, start + offset))
    return Plan(7, start, (segment('approach', 0.0, 1.0), segment('tracking', 1.0, 0.5)))


def test_each_piece_has_its_story_and_each_robot_its_segments() -> None:
    recorder = TimelineRecorder(['ur5e'])
    recorder.add_events([_event(1.0, EventKind.SPAWNED, 7), _event(2.0, EventKind.SPAWNED, 8),
                         _event(2.5, EventKind.SPAWNED, 9),
                         _event(5.0, EventKind.MISSED, 7), _event(6.0, EventKind.GRASPED, 7),
                         _event(9.0, EventKind.PLACED, 7, bin_name='bin_stone'),
                         _event(9.5, EventKind.GRASPED, 7),  # after its end: no story
                         _event(10.0, EventKind.PLACED, 9, bin_name='bin_wood'),  # knocked in
                         _event(12.0, EventKind.LEFT_BELT, 8),
                         _event(3.0, EventKind.GRASPED, 99),  # never spawned
                         _event(4.0, EventKind.MISSED, -1)])
    recorder.add_plan('ur5e', _plan(4.5))
    recorder.add_sample(5.0, 0.0, 0.0)
    doc = recorder.document(20.0, 0.35)
    pieces = {p['object_id']: p for p in doc['pieces']}  # type: ignore[union-attr]
    assert set(pieces) == {7, 8, 9}
    assert pieces[7]['grasped_t_s'] == [6.0] and pieces[7]['missed_t_s'] == [5.0]
    assert (pieces[7]['end'], pieces[7]['end_t_s'], pieces[7]['bin_name']) == (
        'placed', 9.0, 'bin_stone')
    assert (pieces[8]['end'], pieces[8]['end_t_s']) == ('left_belt', 12.0)
    assert (pieces[9]['end'], pieces[9]['bin_name']) == ('pushed_into_bin', 'bin_wood')
    assert doc['unattributed_misses_t_s'] == [4.0]
    (robot,) = doc['robots']  # type: ignore[misc]
    assert robot['name'] == 'ur5e'
    assert [(s['name'], s['start_t_s'], s['end_t_s'], s['object_id'])
            for s in robot['segments']] == [('approach', 4.5, 5.5, 7), ('tracking', 5.5, 6.0, 7)]
    assert doc['samples'] == [{'t_s': 5.0, 'st_per_min': 0.0, 'sr_pct': 0.0}]


def test_a_pieces_pickable_window_is_where_its_path_crosses_the_workspace() -> None:
    robot = load_robot('ur5e')
    window = pickable_window(robot, (-2.0, 0.0, 0.03), 0.0, 0.35, 60.0)
    assert window is not None
    start, end = window
    assert 0.0 < start < end < 60.0
    assert 1.0 < end - start < 10.0  # the UR5e's reach across a 0.35 m/s belt
    # the same piece spawned later has the same window, later
    later = pickable_window(robot, (-2.0, 0.0, 0.03), 10.0, 0.35, 70.0)
    assert later == pytest.approx((start + 10.0, end + 10.0), abs=0.06)
    # far off the belt's side: never in reach
    assert pickable_window(robot, (-2.0, 5.0, 0.03), 0.0, 0.35, 30.0) is None


def test_the_report_writer_carries_the_timeline_only_when_given() -> None:
    report = MetricsAccumulator().report(10.0)
    assert 'timeline' not in report_document(report, {})
    recorder = TimelineRecorder(['delta'])
    doc = report_document(report, {}, timeline=recorder.document(10.0, 0.35))
    assert doc['timeline']['robots'] == [{'name': 'delta', 'segments': []}]  # type: ignore[index]
