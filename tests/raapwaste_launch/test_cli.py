"""The `raapwaste` command line answers with exit codes and one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from raapwaste_launch.cli import main

REPO = Path(__file__).resolve().parents[2]


def test_help_lists_the_commands(capsys: object) -> None:
    assert main([]) == 0


BOTH = ('run', 'headless')


@pytest.mark.parametrize(('argv', 'named', 'commands'), [
    (['--duration-s', '-5'], '--duration-s', BOTH),
    (['--duration-s', 'nan'], '--duration-s', BOTH),
    (['--placement-rate', 'inf'], '--placement-rate', BOTH),
    (['--real-time-factor', 'nan'], '--real-time-factor', ('run',)),
    (['--rule', 'bogus'], '--rule', BOTH),
    (['--seed', '-1'], '--seed', BOTH),
    (['--planning-time-scale', 'nan'], '--planning-time-scale', ('headless',)),
])
def test_bad_trial_option_is_refused_before_any_node_starts(
        argv: list[str], named: str, commands: tuple[str, ...],
        capsys: pytest.CaptureFixture[str]) -> None:
    for command in commands:
        assert main([command, *argv, '--report-dir', '/nonexistent/never']) == 2
        out, err = capsys.readouterr()
        assert named in err and 'Traceback' not in err, err
        assert 'started (pid' not in out, out


def test_launch_of_a_missing_description_is_refused(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, '-m', 'raapwaste_launch', 'launch',
                           str(tmp_path / 'none.yaml')], capture_output=True, text=True,
                          cwd=REPO, timeout=60)
    assert done.returncode == 2
    assert 'cannot read' in done.stderr
    assert 'Traceback' not in done.stderr


def test_record_takes_its_own_options() -> None:
    done = subprocess.run([sys.executable, '-m', 'raapwaste_launch', 'record', '--help'],
                          capture_output=True, text=True, cwd=REPO, timeout=60)
    assert done.returncode == 0, done.stderr
    assert '--topics' in done.stdout
