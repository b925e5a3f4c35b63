"""A line of two robots as the whole graph: one stack per robot over DDS, claims between them.

``raapwaste run --robot delta,delta`` starts one sim, one metrics node and, per robot, a grasp
generator, a scheduler, an executor and a sorting controller in ``/robot1`` and ``/robot2``.
The robots claim pieces on ``/raapwaste/line/claims``; nothing is central. The test listens to
the sim's ground truth itself: who grasped what (``SimEvent.robot``), and where it landed.
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest

from raapwaste_robots import load_cell
from raapwaste_robots.line import line_material_bins
from tests.raapwaste_launch.test_trial_graph import EventListener
from tests.ros_helpers import NodeProcess, venv_bin
from tests.trial_reports import assert_every_piece_accounted

pytestmark = pytest.mark.graph

DURATION_S = 40.0
WALL_LIMIT_S = 420.0  # ten nodes on two cores, at the pace of the slowest; and a failure's wait
FAIL_AT_S = 12.0


@pytest.fixture
def listener(rclpy_context: Any) -> Any:
    events = EventListener(rclpy_context)
    yield events
    events.node.destroy_node()


def run_line(tmp_path: Path, listener: EventListener, *args: str) -> tuple[dict[str, Any], str]:
    """Two deltas at PR 60 as fast as the graph keeps up; the report and the output."""
    cmd = [venv_bin('raapwaste'), 'run', '--robot', 'delta,delta', '--placement-rate', '60',
           '--duration-s', str(DURATION_S), '--real-time-factor', 'max',
           '--report-dir', str(tmp_path / 'report'), *args]
    trial = NodeProcess(cmd, 'line_trial', tmp_path)
    try:
        ended = listener.spin_while(trial, WALL_LIMIT_S)
    finally:
        code = trial.stop()
    output = trial.log_path.read_text(errors='replace')
    assert ended and code == 0, f'exit code {code}\n{output[-6000:]}'
    assert 'Traceback' not in output, output[-6000:]
    return dict(json.loads((tmp_path / 'report' / 'report.json').read_text())), output


def graspers(listener: EventListener) -> dict[int, set[int]]:
    """Piece → every robot that grasped it, by the sim's ground truth."""
    from raapwaste_msgs.msg import SimEvent

    by_piece: dict[int, set[int]] = defaultdict(set)
    for event in listener.of_kind(SimEvent.GRASPED):
        by_piece[int(event.object_id)].add(int(event.robot))
    return by_piece


def assert_sorted_right(listener: EventListener) -> None:
    from raapwaste_msgs.msg import SimEvent

    cell = load_cell(name='delta')
    right = line_material_bins([cell, cell])
    placed = listener.of_kind(SimEvent.PLACED)
    wrong = [(e.object_id, e.material, e.bin) for e in placed if e.bin not in right[e.material]]
    assert wrong == [], f'pieces in a wrong bin: {wrong}'
    assert listener.of_kind(SimEvent.DROPPED) == []


def test_two_robots_sort_pieces_and_none_twice(ros_domain: int, listener: EventListener,
                                               tmp_path: Path) -> None:
    report, _ = run_line(tmp_path, listener)
    by_piece = graspers(listener)
    twice = {piece: robots for piece, robots in by_piece.items() if len(robots) > 1}
    assert twice == {}, f'pieces grasped by two robots: {twice}'
    per_robot = {robot: sum(1 for robots in by_piece.values() if robot in robots)
                 for robot in (0, 1)}
    assert per_robot[0] > 0 and per_robot[1] > 0, per_robot  # both robots sorted
    assert_sorted_right(listener)
    line = report['line']
    assert line['picked_twice'] == 0 and line['failures'] == []
    assert set(line['robots']) == {'robot1', 'robot2'}
    for name, robot in line['robots'].items():
        assert robot['placed_correct'] > 0, (name, robot)
        assert robot['claiming']['lost_after_start'] == 0, (name, robot)
        assert robot['claims']['claimed'] >= robot['placed_correct'], (name, robot)
    assert report['valid'], report['pacing']
    assert {n.split('/')[0] for n in report['pacing']['nodes']} == {'robot1', 'robot2'}
    assert_every_piece_accounted(report)


def test_when_a_robots_stack_dies_the_line_goes_on(ros_domain: int, listener: EventListener,
                                                   tmp_path: Path) -> None:
    """``--fail-robot robot1@12``: robot1's four processes killed mid-trial; its claims lapse,
    robot2 takes its pieces, the launch goes on to the trial's end (the robots' nodes are not
    required), and the report says what happened."""
    from raapwaste_msgs.msg import SimEvent
    from raapwaste_runtime.stamps import time_to_s

    report, output = run_line(tmp_path, listener, '--fail-robot', f'robot1@{FAIL_AT_S:g}')
    killed = re.search(r'killed (.*) \(a failure injected\)', output)
    assert killed is not None, output[-6000:]
    assert sorted(killed.group(1).split(', ')) == [
        f'robot1/{node}' for node in ('raapwaste_executor', 'raapwaste_grasp_generator',
                                      'raapwaste_scheduler', 'raapwaste_sorting_controller')]
    line = report['line']
    assert [f['robot'] for f in line['failures']] == ['robot1']
    assert line['failures'][0]['t_s'] == pytest.approx(FAIL_AT_S, abs=2.0)
    second = line['robots']['robot2']
    assert second['claims']['peers_lapsed'] == 1
    assert line['picked_twice'] == 0
    after = [e for e in listener.of_kind(SimEvent.GRASPED)
             if e.robot == 1 and time_to_s(e.header.stamp) > FAIL_AT_S + 2.0]
    assert after, 'robot2 grasped nothing after robot1 died'
    twice = {p: r for p, r in graspers(listener).items() if len(r) > 1}
    assert twice == {}, twice
    # robot1's silence is the failure the line reports: the rest of the trial stays valid
    assert report['valid'] and report['pacing']['failed_robots'] == ['robot1']
    assert 'failed: robot1 at' in output
