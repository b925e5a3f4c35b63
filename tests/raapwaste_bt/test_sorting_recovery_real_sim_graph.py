"""The sorting tree recovers from missed grasps on the REAL sim, the whole graph in processes.

The trial's launch description, with one change: the sim's vacuum cup needs its centre
*exactly* on the object's (tolerance 0 m), so every grasp misses — a missed grasp as the
sim's attach rule decides it, not as a fake says. The tree must see each miss (gripper state
after the grasp), cancel, release, go home, retry and, after ``max_attempts``, skip the object
and go on to the next. Judged by the sim's ground-truth events and the tree's diagnostics.
"""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
import yaml

from raapwaste_launch.trial import TRIAL_DESCRIPTION
from tests.ros_helpers import REPO, NodeProcess, venv_bin

pytestmark = pytest.mark.graph

DURATION_S = 50.0
WALL_LIMIT_S = 240.0


def missing_grasps_description(tmp_path: Path) -> Path:
    """The trial description with a sim whose every vacuum grasp misses."""
    description = yaml.safe_load(TRIAL_DESCRIPTION.read_text())
    for node in description['nodes']:
        node['params_files'] = [str(REPO / f) for f in node.get('params_files', [])]
        if node['name'] == 'raapwaste_sim':
            # The file's node-specific value would win over a wildcard -p: set it here.
            node['parameters']['gripper.vacuum_centre_tolerance_m'] = 0.0
    path = tmp_path / 'config' / 'launch' / 'missing_grasps.yaml'
    path.parent.mkdir(parents=True)
    path.write_text(yaml.safe_dump(description))
    return path


class Observer:
    """Ground-truth events and the sorting controller's diagnostics."""

    def __init__(self, context: Any) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.node import Node
        from rclpy.qos import QoSProfile

        from raapwaste_msgs.msg import SimEvent

        self.events: list[Any] = []
        self.tree: dict[str, str] = {}
        self.node = Node('recovery_test', context=context)
        self.node.create_subscription(SimEvent, '/raapwaste/sim/events', self.events.append,
                                      QoSProfile(depth=1000))
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 50)

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            if status.name.startswith('raapwaste_sorting_controller'):
                self.tree = {kv.key: kv.value for kv in status.values}

    def spin_while(self, process: NodeProcess, timeout_s: float) -> bool:
        import rclpy

        deadline = time.monotonic() + timeout_s
        while process.alive() and time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.05)
        return not process.alive()

    def count(self, kind: int) -> int:
        return sum(1 for e in self.events if e.event == kind)


def test_missed_grasps_are_recovered_and_the_object_skipped(
        ros_domain: int, rclpy_context: Any, tmp_path: Path) -> None:
    from raapwaste_msgs.msg import SimEvent

    observer = Observer(rclpy_context)
    cmd = [venv_bin('raapwaste'), 'launch', str(missing_grasps_description(tmp_path)),
           '--set', 'robot=delta', '--set', f'duration_s={DURATION_S}',
           '--set', 'real_time_factor=2.0', '--set', f'report_dir={tmp_path / "report"}']
    trial = NodeProcess(cmd, 'missing_grasps_trial', tmp_path)
    try:
        ended = observer.spin_while(trial, WALL_LIMIT_S)
    finally:
        code = trial.stop()
        observer.node.destroy_node()
    output = trial.log_path.read_text(errors='replace')
    assert ended and code == 0, f'exit code {code}\n{output[-6000:]}'
    tree = observer.tree
    assert observer.count(SimEvent.MISSED) >= 2, output[-4000:]
    assert observer.count(SimEvent.GRASPED) == 0 and observer.count(SimEvent.PLACED) == 0
    # Every miss was seen by the tree as a miss (not as a timeout or an error) ...
    assert int(tree['missed_grasps']) >= 2, tree
    assert int(tree['failed']) >= int(tree['missed_grasps'])
    # ... the tree went on to other objects, and one missed max_attempts (2) times is skipped
    # (after a recovery the object has often ridden out of reach: then there is no 2nd try).
    missed = Counter(e.object_id for e in observer.events if e.event == SimEvent.MISSED)
    excluded = {int(i) for i in tree['excluded'].split(',') if i}
    assert len(missed) >= 2, missed
    assert {oid for oid, n in missed.items() if n >= 2} <= excluded, (missed, tree)
    assert int(tree['skipped']) == len(excluded)
    assert int(tree['sorted']) == 0
    # Each recovery released the cup and took the robot home: it was never stuck.
    assert 'plan ended SUCCEEDED: 1 segments executed' in output  # a way home
