"""``run_node``: a ``-p`` on the command line wins over the parameter files, wherever it stands;
a node whose context ends under it still ends cleanly."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from raapwaste_runtime.node_main import parameters_last

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(('argv', 'expected'), [
    (['n', '--ros-args', '-p', 'a:=1', '--params-file', 'f'],
     ['n', '--ros-args', '--params-file', 'f', '-p', 'a:=1']),
    (['n', '--ros-args', '--param', 'a:=1', '--params-file', 'f', '--', 'own', '-p', 'x'],
     ['n', '--ros-args', '--params-file', 'f', '--param', 'a:=1', '--', 'own', '-p', 'x']),
    (['n', '--ros-args', '-p', 'a:=1', '--', '--ros-args', '--params-file', 'f'],
     ['n', '--ros-args', '--', '--ros-args', '--params-file', 'f', '-p', 'a:=1']),
    (['n', '-p', 'own'], ['n', '-p', 'own']),
])
def test_parameters_move_after_the_files(argv: list[str], expected: list[str]) -> None:
    assert parameters_last(argv) == expected


@pytest.mark.graph
@pytest.mark.parametrize('before', [True, False], ids=['p-before-files', 'p-after-files'])
def test_a_command_line_parameter_changes_what_the_node_runs(before: bool,
                                                             ros_domain: int) -> None:
    files = ['--params-file', 'config/scheduler.yaml', '--params-file',
             'config/scheduler/ur5e.yaml']
    override = ['-p', 'rule:=fifo']
    ros_args = override + files if before else files + override
    exe = str(Path(sys.executable).parent / 'raapwaste-scheduler')
    proc = subprocess.Popen([exe, '--ros-args', *ros_args], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            if 'scheduling for' in line:
                break
        else:
            pytest.fail('the scheduler did not start')
        assert 'rule fifo' in line, line
    finally:
        proc.terminate()
        proc.wait(timeout=20)


_ENDS_ITS_OWN_CONTEXT = '''
import sys
import rclpy
from rclpy.node import Node
from raapwaste_runtime.node_main import run_node

class EndsItsContext(Node):
    def __init__(self):
        super().__init__('ends_its_context')
        self.create_timer(0.05, self._end)

    def _end(self):
        async def never_run():
            pass
        self.executor.create_task(never_run)  # pending when the context goes
        rclpy.try_shutdown(context=self.context)

sys.exit(run_node(EndsItsContext, sys.argv))
'''


@pytest.mark.graph
def test_a_context_ended_under_a_pending_task_ends_the_node_cleanly(ros_domain: int) -> None:
    proc = subprocess.run([sys.executable, '-c', _ENDS_ITS_OWN_CONTEXT], cwd=REPO,
                          capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    assert 'Traceback' not in proc.stderr, proc.stderr
