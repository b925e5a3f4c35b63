"""The launcher starts every node, prefixes their logs, and ends with the right exit code."""

from __future__ import annotations

import io
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from raapwaste_launch.description import (
    LaunchDescription,
    LaunchDescriptionError,
    NodeSpec,
    load_description,
)
from raapwaste_launch.launcher import Launcher, LaunchExit

SLEEPER = '''
import signal, sys, time
signal.signal(signal.SIGINT, lambda *_: sys.exit(0))
print('up', sys.argv[1:], flush=True)
time.sleep(60)
'''


def script(tmp_path: Path, name: str, body: str) -> str:
    path = tmp_path / name
    path.write_text(f'#!{sys.executable}\n{body}')
    path.chmod(0o755)
    return str(path)


def run_launcher(nodes: list[NodeSpec], stop_after_s: float | None = None
                 ) -> tuple[int, str, Launcher]:
    out = io.StringIO()
    launcher = Launcher(LaunchDescription('t', tuple(nodes)), out=out, colour=False,
                        shutdown_timeout_s=3.0)
    if stop_after_s is not None:
        threading.Timer(stop_after_s, launcher.request_stop).start()
    return int(launcher.run(poll_s=0.02)), out.getvalue(), launcher


def launch(nodes: list[NodeSpec], stop_after_s: float | None = None) -> tuple[int, str]:
    code, log, _ = run_launcher(nodes, stop_after_s)
    return code, log


def test_interrupt_stops_every_node(tmp_path: Path) -> None:
    sleeper = script(tmp_path, 'sleeper', SLEEPER)
    code, log, launcher = run_launcher([NodeSpec('a', sleeper), NodeSpec('b', sleeper)],
                                       stop_after_s=1.5)
    assert code == LaunchExit.INTERRUPTED
    assert '[a] up' in log and '[b] up' in log
    assert "'--ros-args', '-r', '__node:=a', '--params-file'" in log
    # SIGINT reached both: each left through its handler with exit code 0, none was killed.
    assert launcher.exit_codes() == {'a': 0, 'b': 0}


def test_node_ending_the_launch_gives_exit_ok(tmp_path: Path) -> None:
    sleeper = script(tmp_path, 'sleeper', SLEEPER)
    done = script(tmp_path, 'done', 'import time; time.sleep(0.5); print("trial over")')
    code, log = launch([NodeSpec('sim', sleeper), NodeSpec('trial', done, ends_launch=True)])
    assert code == LaunchExit.OK
    assert '[trial] trial over' in log
    assert 'ended the launch' in log


def test_required_node_death_shuts_down_the_graph(tmp_path: Path) -> None:
    sleeper = script(tmp_path, 'sleeper', SLEEPER)
    crash = script(tmp_path, 'crash', 'import sys, time; time.sleep(0.3); sys.exit(7)')
    code, log = launch([NodeSpec('a', sleeper), NodeSpec('crash', crash, required=True)])
    assert code == LaunchExit.REQUIRED_NODE_DIED
    assert 'required node crash died (code 7)' in log


def test_killed_required_node_is_noticed(tmp_path: Path) -> None:
    pid_file = tmp_path / 'pid'
    victim = script(tmp_path, 'victim', f'''
import os, time
open({str(pid_file)!r}, 'w').write(str(os.getpid()))
time.sleep(60)
''')
    sleeper = script(tmp_path, 'sleeper', SLEEPER)

    def kill_later() -> None:
        deadline = time.monotonic() + 20
        while not pid_file.exists() or not pid_file.read_text():
            if time.monotonic() > deadline:
                return
            time.sleep(0.05)
        os.kill(int(pid_file.read_text()), signal.SIGKILL)

    threading.Thread(target=kill_later, daemon=True).start()
    code, log = launch([NodeSpec('a', sleeper), NodeSpec('victim', victim)])
    assert code == LaunchExit.REQUIRED_NODE_DIED
    assert '[victim] killed by SIGKILL' in log


def test_respawn_restarts_an_optional_node(tmp_path: Path) -> None:
    flaky = script(tmp_path, 'flaky', 'import sys; print("flaky run"); sys.exit(1)')
    code, log = launch([NodeSpec('flaky', flaky, required=False, respawn=True,
                                 respawn_delay_s=0.05, max_respawns=2)])
    assert log.count('flaky run') == 3
    assert code == LaunchExit.NODE_FAILED


def test_missing_executable_is_a_failed_start(tmp_path: Path) -> None:
    code, log = launch([NodeSpec('ghost', str(tmp_path / 'no-such-node'))])
    assert code == LaunchExit.REQUIRED_NODE_DIED
    assert 'cannot start' in log


def test_description_substitutes_settings_and_overrides(tmp_path: Path) -> None:
    (tmp_path / 'config' / 'launch').mkdir(parents=True)
    (tmp_path / 'config' / 'x.yaml').write_text('a: {ros__parameters: {}}\n')
    path = tmp_path / 'config' / 'launch' / 'd.yaml'
    path.write_text('''
settings: {robot: ur5e, rate: 20.0}
nodes:
  - name: scheduler
    executable: raapwaste-scheduler
    params_files: [config/x.yaml]
    parameters: {robot: '${robot}', pr: '${rate}', label: 'r-${robot}'}
    remaps: {/a: /b}
''')
    description = load_description(path, overrides={'robot': 'delta'})
    spec = description.nodes[0]
    assert spec.parameters == {'robot': 'delta', 'pr': 20.0, 'label': 'r-delta'}
    args = spec.ros_args()
    assert args[:4] == ['--ros-args', '-r', '__node:=scheduler', '--params-file']
    assert '-p' in args and 'pr:=20.0' in args and '/a:=/b' in args


@pytest.mark.parametrize('text, words', [
    ('nodes: []', ['non-empty "nodes"']),
    ('nodes: [{name: a}]', ['nodes[0].executable']),
    ('nodes: [{name: a, executable: b, colour: red}]', ['unknown keys', 'colour']),
    ('nodes: [{name: a, executable: b, parameters: {x: "${nope}"}}]', ['${nope}']),
    ('nodes: [{name: a, executable: b}, {name: a, executable: c}]', ['used twice']),
    ('nodes: [{name: a, executable: b, params_files: [missing.yaml]}]', ['does not exist']),
])
def test_bad_descriptions_are_refused_with_the_key(tmp_path: Path, text: str,
                                                   words: list[str]) -> None:
    path = tmp_path / 'd.yaml'
    path.write_text(text)
    with pytest.raises(LaunchDescriptionError) as err:
        load_description(path, base=tmp_path)
    for word in words:
        assert word in str(err.value)


def test_only_if_includes_a_node_by_setting(tmp_path: Path) -> None:
    path = tmp_path / 'd.yaml'
    path.write_text('''
settings: {detector: ground_truth}
nodes:
  - {name: sim, executable: s}
  - {name: perception, executable: p, only_if: {detector: perception}}
''')
    assert [n.name for n in load_description(path, base=tmp_path).nodes] == ['sim']
    both = load_description(path, {'detector': 'perception'}, base=tmp_path)
    assert [n.name for n in both.nodes] == ['sim', 'perception']


def test_shipped_trial_description_loads() -> None:
    from raapwaste_launch.trial import TRIAL_DESCRIPTION

    description = load_description(TRIAL_DESCRIPTION, {'robot': 'delta'})
    names = [n.name for n in description.nodes]
    assert 'raapwaste_sim' in names and 'raapwaste_perception' not in names
    assert [n for n in description.nodes if n.ends_launch]


def test_merged_parameters_override_files_in_order(tmp_path: Path) -> None:
    first = tmp_path / 'common.yaml'
    first.write_text("/**: {ros__parameters: {use_sim_time: true, k: 1}}\n")
    second = tmp_path / 'node.yaml'
    second.write_text('sched: {ros__parameters: {k: 2, rule: FIFO}}\nother: {ros__parameters: '
                      '{k: 9}}\n')
    spec = NodeSpec('sched', 'x', params_files=(first, second), parameters={'rule': 'SPT'})
    assert spec.merged_parameters() == {'use_sim_time': True, 'k': 2, 'rule': 'SPT'}
    args = spec.ros_args(tmp_path)
    assert args[-2:] == ['--params-file', str(tmp_path / 'sched.yaml')]
    # '/**': the file is the node's own, and a node's name alone would not match it in a
    # namespace (a robot's of a line)
    assert yaml.safe_load((tmp_path / 'sched.yaml').read_text()) == {
        '/**': {'ros__parameters': {'use_sim_time': True, 'k': 2, 'rule': 'SPT'}}}


def test_node_ending_the_launch_killed_by_a_signal_counts_as_a_required_node_death(
        tmp_path: Path) -> None:
    sleeper = script(tmp_path, 'sleeper', SLEEPER)
    killed = script(tmp_path, 'killed',
                    'import os, time; time.sleep(0.3); os.kill(os.getpid(), 9)')
    code, log = launch([NodeSpec('sim', sleeper), NodeSpec('metrics', killed, ends_launch=True)])
    assert code == LaunchExit.REQUIRED_NODE_DIED
    assert '[metrics] killed by SIGKILL' in log
    assert 'ended the launch' not in log


WATCHED = '''
import os, time
from raapwaste_runtime.node_main import watch_launcher
print('node pid', os.getpid(), 'watching', watch_launcher(), flush=True)
time.sleep(60)
'''

LAUNCH_ONE = '''
import sys
from raapwaste_launch.description import LaunchDescription, NodeSpec
from raapwaste_launch.launcher import Launcher
print('launcher params dir prefix', flush=True)
sys.exit(int(Launcher(LaunchDescription('t', (NodeSpec('watched', sys.argv[1]),))).run()))
'''


def test_nodes_and_temp_files_do_not_outlive_a_killed_launcher(tmp_path: Path) -> None:
    import subprocess

    from raapwaste_launch.launcher import PARAMS_DIR_PREFIX, remove_orphaned_params_dirs

    watched = script(tmp_path, 'watched', WATCHED)
    proc = subprocess.Popen([sys.executable, '-c', LAUNCH_ONE, watched], stdout=subprocess.PIPE,
                            text=True, env={**os.environ, 'TMPDIR': str(tmp_path)})
    assert proc.stdout is not None
    node_pid = None
    deadline = time.monotonic() + 30.0
    while node_pid is None and time.monotonic() < deadline:
        line = proc.stdout.readline()
        if 'node pid' in line:
            words = line.split()
            node_pid = int(words[words.index('pid') + 1])
            assert words[-1] == str(proc.pid), line  # it knows its launcher
    assert node_pid is not None
    params_dirs = list(tmp_path.glob(f'{PARAMS_DIR_PREFIX}{proc.pid}-*'))
    assert params_dirs
    proc.kill()
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        try:
            os.kill(node_pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        os.kill(node_pid, signal.SIGKILL)
        pytest.fail('the node outlived its launcher')
    assert remove_orphaned_params_dirs(tmp_path) == params_dirs
    assert not params_dirs[0].exists()
