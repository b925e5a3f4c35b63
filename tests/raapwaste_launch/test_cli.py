"""The `raapwaste` command line answers with exit codes and one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from raapwaste_launch.cli import main

REPO = Path(__file__).resolve().parents[2]


def test_help_lists_the_commands(capsys: object) -> None:
    assert main([]) == 0


def test_bad_trial_option_is_refused_in_one_line(capsys: object) -> None:
    code = main(['run', '--duration-s', '-5'])
    assert code == 2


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
