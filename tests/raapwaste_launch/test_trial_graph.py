"""The whole graph as separate processes: a short trial sorts objects into the right bins.

``raapwaste run`` launches every node of ``config/launch/sorting_trial.yaml`` in its own
process (sim, grasp generator, scheduler, executor, sorting controller, metrics) on this test's
ROS_DOMAIN_ID. The test listens to the sim's ground-truth events itself, so what it asserts is
what physically happened in the sim — not what the planner or the tree believe — and checks
the metrics report against them.

The trial runs at real time: the graph's DDS round trips are wall time, and at a factor f
every millisecond of them costs f ms of sim time while the object rides on. At f = 2, on 2
cores shared with other work (load average ~9), segments ended TIMED_OUT and objects were
missed in 8 trials of 12; at f = 1 none was in 4. How fast the graph can go is
bench/bench_trial.py's question, not this test's.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from raapwaste_robots import load_cell
from tests.ros_helpers import NodeProcess, venv_bin
from tests.trial_reports import assert_every_piece_accounted

pytestmark = pytest.mark.graph

REAL_TIME_FACTOR = 1.0
DURATION_S = 45.0
WALL_LIMIT_S = 240.0  # startup (~15 s) + 45 s sim at f = 1, with room for a loaded machine


class EventListener:
    """Collects /raapwaste/sim/events (reliable, depth 1000, as the sim publishes them)."""

    def __init__(self, context: Any) -> None:
        from rclpy.node import Node
        from rclpy.qos import QoSProfile

        from raapwaste_msgs.msg import SimEvent

        self.events: list[Any] = []
        self.node = Node('trial_graph_test', context=context)
        self.node.create_subscription(SimEvent, '/raapwaste/sim/events', self.events.append,
                                      QoSProfile(depth=1000))

    def spin_while(self, process: NodeProcess, timeout_s: float, until: Any = None) -> bool:
        """Spin while ``process`` runs (at most ``timeout_s``, or until ``until()``); True when
        it ended."""
        import rclpy

        deadline = time.monotonic() + timeout_s
        while process.alive() and time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.05)
            if until is not None and until():
                return False
        for _ in range(20):  # the last events may still be on their way
            rclpy.spin_once(self.node, timeout_sec=0.01)
        return not process.alive()

    def of_kind(self, kind: int) -> list[Any]:
        """The events of ``kind`` in the trial: the sim runs on while the graph shuts down,
        and the report counts only what is stamped within ``DURATION_S``."""
        from raapwaste_runtime.stamps import time_to_s

        return [e for e in self.events
                if e.event == kind and time_to_s(e.header.stamp) <= DURATION_S]


@pytest.fixture
def listener(rclpy_context: Any) -> Iterator[EventListener]:
    events = EventListener(rclpy_context)
    yield events
    events.node.destroy_node()


def run_trial_process(robot: str, tmp_path: Path, listener: EventListener,
                      gripper: str = 'vacuum', real_time_factor: str = str(REAL_TIME_FACTOR),
                      during: Any = None) -> dict[str, Any]:
    """``raapwaste run`` for ``robot`` and ``gripper``; the report, after the ground-truth
    checks. ``during(listener)``, if given, runs once the first object is placed."""
    cmd = [venv_bin('raapwaste'), 'run', '--robot', robot, '--gripper', gripper,
           '--duration-s', str(DURATION_S),
           '--real-time-factor', real_time_factor, '--placement-rate', '20',
           '--report-dir', str(tmp_path / 'report')]
    trial = NodeProcess(cmd, f'trial_{robot}_{gripper}', tmp_path)
    try:
        if during is not None:
            from raapwaste_msgs.msg import SimEvent

            assert listener.spin_while(trial, WALL_LIMIT_S,
                                       until=lambda: listener.of_kind(SimEvent.PLACED)) is False
            during(listener, trial)
        ended = listener.spin_while(trial, WALL_LIMIT_S)
    finally:
        code = trial.stop()
    output = trial.log_path.read_text(errors='replace')
    assert ended and code == 0, f'exit code {code}\n{output[-6000:]}'
    # Every node shuts down cleanly: nothing runs on a destroyed node or an invalid context.
    for sign in ('Traceback', 'never retrieved', 'context is invalid', 'Destroyable'):
        assert sign not in output, f'{sign!r} in the trial output\n{output[-6000:]}'
    return dict(json.loads((tmp_path / 'report' / 'report.json').read_text()))


def assert_sorted_by_ground_truth(report: dict[str, Any], listener: EventListener,
                                  min_placed: int) -> None:
    from raapwaste_msgs.msg import SimEvent

    bins = load_cell().material_bins
    placed = listener.of_kind(SimEvent.PLACED)
    wrong = [(e.object_id, e.material, e.bin) for e in placed if bins[e.material] != e.bin]
    assert len(placed) >= min_placed, f'only {len(placed)} objects placed'
    assert wrong == [], f'objects placed in the wrong bin: {wrong}'
    assert listener.of_kind(SimEvent.DROPPED) == []
    counts = report['counts']
    # The metrics node saw the same ground truth (it may end a few events earlier).
    assert len(placed) - 1 <= counts['placed_correct'] <= len(placed)
    assert counts['placed_wrong'] == 0
    # Below capacity nearly every approach is a grasp, and every grasp ends in a bin.
    assert counts['grasped'] >= counts['approached'] - 1
    assert counts['placed_correct'] >= counts['grasped'] - 1
    assert report['metrics']['sorting_throughput_per_min'] == pytest.approx(
        counts['placed_correct'] / (DURATION_S / 60.0))
    assert_every_piece_accounted(report)
    assert_paced(report)


PACED = {'raapwaste_grasp_generator', 'raapwaste_scheduler', 'raapwaste_executor',
         'raapwaste_sorting_controller'}


def assert_paced(report: dict[str, Any]) -> None:
    """The sim kept within its bound of every paced node: the trial is valid."""
    pacing = report['pacing']
    assert pacing is not None and report['valid'], pacing
    assert set(pacing['nodes']) == PACED
    # the clock never runs past the bound; the figures are rounded to 1e-4
    allowed_s = pacing['max_lag_bound_s'] + 1e-4
    for name, node in pacing['nodes'].items():
        assert not node['silent'] and node['max_lag_s'] <= allowed_s, (name, node)
    assert report['real_time_factor_reached'] > 0.0


@pytest.mark.parametrize('gripper', ['vacuum', 'finger'])
def test_ur5e_trial_sorts_objects_into_their_bins(ros_domain: int, listener: EventListener,
                                                  tmp_path: Path, gripper: str) -> None:
    report = run_trial_process('ur5e', tmp_path, listener, gripper)
    assert report['trial']['gripper'] == gripper
    # The UR5e's cycle is ~4.7 s and the first object reaches it ~8 s in.
    assert_sorted_by_ground_truth(report, listener, min_placed=3)


@pytest.mark.parametrize('gripper', ['vacuum', 'finger'])
def test_delta_trial_sorts_objects_into_their_bins(ros_domain: int, listener: EventListener,
                                                   tmp_path: Path, gripper: str) -> None:
    report = run_trial_process('delta', tmp_path, listener, gripper)
    assert report['trial']['gripper'] == gripper
    assert_sorted_by_ground_truth(report, listener, min_placed=4)


def test_at_max_speed_the_graph_keeps_pace(ros_domain: int, listener: EventListener,
                                           tmp_path: Path) -> None:
    """``--real-time-factor max``: the sim runs as fast as the slowest node keeps up."""
    report = run_trial_process('delta', tmp_path, listener, real_time_factor='max')
    assert_sorted_by_ground_truth(report, listener, min_placed=4)


def test_while_the_protective_stop_is_latched_the_tree_sends_no_plans(
        ros_domain: int, listener: EventListener, tmp_path: Path) -> None:
    """The stop latched mid-trial: the tree holds (the executor refuses at most the plan
    already on its way), and sorts again after the reset."""
    import rclpy
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger

    from raapwaste_msgs.msg import SimEvent

    node = listener.node
    stop = node.create_publisher(Bool, '/raapwaste/protective_stop', 10)
    reset = node.create_client(Trigger, '/raapwaste/reset_protective_stop')
    placed_during_stop: list[int] = []

    def stop_then_reset(events: EventListener, trial: NodeProcess) -> None:
        for _ in range(5):
            stop.publish(Bool(data=True))
            rclpy.spin_once(node, timeout_sec=0.05)
        events.spin_while(trial, 3.0, until=lambda: False)  # a plan under way may still end
        before = len(events.of_kind(SimEvent.PLACED))
        events.spin_while(trial, 8.0, until=lambda: False)
        placed_during_stop.append(len(events.of_kind(SimEvent.PLACED)) - before)
        assert reset.wait_for_service(timeout_sec=10.0)
        future = reset.call_async(Trigger.Request())
        while not future.done():
            rclpy.spin_once(node, timeout_sec=0.05)

    report = run_trial_process('ur5e', tmp_path, listener, during=stop_then_reset)
    output = (tmp_path / 'trial_ur5e_vacuum.log').read_text(errors='replace')
    assert placed_during_stop == [0]
    assert 'protective stop latched' in output and 'sorting again' in output, output[-4000:]
    # Before: the tree sent about 5 plans a second for the executor to refuse.
    assert output.count('plan ended PROTECTIVELY_STOPPED') <= 2, output[-4000:]
    assert len(listener.of_kind(SimEvent.PLACED)) > 1  # sorting went on after the reset
    assert_every_piece_accounted(report)
