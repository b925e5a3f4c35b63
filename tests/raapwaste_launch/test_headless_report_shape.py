"""The headless report has the keys of the metrics node's report.json (plus mode and run)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip('rclpy')

from raapwaste_launch.headless import MODE, report_dict  # noqa: E402
from raapwaste_robots.materials import Material  # noqa: E402
from raapwaste_sim.events import EventKind, SimEvent  # noqa: E402
from raapwaste_sim.metrics import compute_metrics  # noqa: E402

TRIAL = {'robot': 'delta', 'gripper': 'vacuum', 'rule': 'SPT', 'placement_rate_per_min': 20.0,
         'seed': 1, 'duration_s': 60.0, 'detector': 'ground_truth', 'cell': 'delta',
         'motion_profile': 'conservative'}


def keys(value: object, prefix: str = '') -> set[str]:
    if not isinstance(value, dict):
        return {prefix}
    return {k for name, v in value.items() for k in keys(v, f'{prefix}/{name}')}


def test_headless_report_matches_the_metrics_nodes_file(rclpy_context: object,
                                                        tmp_path: Path) -> None:
    from rclpy.parameter import Parameter

    from raapwaste_sim.conversions import metrics_msg
    from raapwaste_sim.metrics_node import MetricsNode

    events = [SimEvent(1.0, EventKind.SPAWNED, 1, Material.STONE),
              SimEvent(5.0, EventKind.GRASPED, 1, Material.STONE),
              SimEvent(7.0, EventKind.PLACED, 1, Material.STONE, bin_name='bin_stone')]
    report = compute_metrics(events, [1], 60.0, {Material.STONE: 'bin_stone'})
    node = MetricsNode(parameter_overrides=[
        Parameter(name, value=value) for name, value in TRIAL.items()] + [
        Parameter('report_dir', value=str(tmp_path))])
    try:
        node._write(report)  # the node's own writer, on the same report
    finally:
        node.destroy_node()
    graph = json.loads((tmp_path / 'report.json').read_text())
    from raapwaste_sim.timeline import TimelineRecorder

    timeline = TimelineRecorder([str(TRIAL['robot'])]).document(60.0, 0.35)
    headless = json.loads(json.dumps(report_dict(report, TRIAL, {'wall_s': 1.0}, timeline)))
    # both carry the robot-cell contacts now: the graph's sim sends them on /diagnostics
    assert keys(headless) - keys(graph) == {'/mode', '/run/wall_s'}
    assert keys(graph) <= keys(headless)
    assert headless['mode'] == MODE
    for name in ('metrics', 'counts', 'by_material', 'trial'):
        assert headless[name] == graph[name]
    msg = metrics_msg(report, 0.0)
    assert headless['metrics']['placement_rate_per_min'] == pytest.approx(
        msg.placement_rate_per_min)


def test_the_live_metrics_carry_every_terminal_bucket() -> None:
    """/raapwaste/metrics adds up as the report does: spawned = the sum of the buckets."""
    from raapwaste_sim.conversions import BUCKET_FIELDS, metrics_msg

    events = [SimEvent(1.0, EventKind.SPAWNED, 1, Material.STONE),
              SimEvent(1.5, EventKind.SPAWNED, 2, Material.WOOD),
              SimEvent(2.0, EventKind.SPAWNED, 3, Material.STONE),
              SimEvent(5.0, EventKind.GRASPED, 1, Material.STONE),
              SimEvent(6.0, EventKind.DROPPED, 3, Material.STONE)]
    msg = metrics_msg(compute_metrics(events, [1, 2, 3], 60.0, {}), 60.0)
    for counts in (msg.total, *msg.per_material):
        assert counts.spawned == sum(getattr(counts, b) for b in BUCKET_FIELDS), counts.material
    assert (msg.total.held_at_end, msg.total.on_belt_at_end, msg.total.fell_off_belt) == (1, 1, 1)
    not_buckets = {'material', 'spawned', 'detected', 'planned', 'approached', 'grasped', 'missed'}
    assert set(msg.total.get_fields_and_field_types()) - not_buckets == set(BUCKET_FIELDS)


def test_a_trial_whose_robot_touched_the_cell_is_not_valid() -> None:
    from raapwaste_sim.contacts import CellContact

    events = [SimEvent(1.0, EventKind.SPAWNED, 1, Material.STONE)]
    report = compute_metrics(events, [1], 60.0, {Material.STONE: 'bin_stone'})
    hit = CellContact(12.5, 'wrist_1_link', 'bin_stone#wall_x_min', 0.004)
    clean = report_dict(report, TRIAL, {'wall_s': 1.0})
    failed = report_dict(report, TRIAL, {'wall_s': 1.0}, contacts=[hit])
    assert clean['valid'] and clean['robot_cell_contacts'] == {'count': 0, 'first': []}
    assert not failed['valid']
    assert failed['robot_cell_contacts']['count'] == 1
    assert failed['robot_cell_contacts']['first'][0]['body'] == 'bin_stone#wall_x_min'
