"""The set-up: a second call with nothing changed is a no-op; half-done set-ups are redone."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BOOTSTRAP = REPO / 'tools' / 'bootstrap.py'
VENV = REPO / '.venv'


def run_bootstrap() -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.base_prefix + '/bin/python3', str(BOOTSTRAP)],
                          capture_output=True, text=True, timeout=600)


def test_second_call_does_nothing_and_says_nothing() -> None:
    first = run_bootstrap()
    assert first.returncode == 0, first.stderr
    again = run_bootstrap()
    assert again.returncode == 0, again.stderr
    assert '[setup] installing' not in again.stderr
    assert '[setup] building' not in again.stderr
    assert (VENV / '.raapwaste-setup-complete').exists()


def test_a_missing_step_stamp_redoes_that_step_only() -> None:
    stamps_path = VENV / '.raapwaste-stamps.json'
    stamps = json.loads(stamps_path.read_text())
    stamps.pop('project')
    stamps_path.write_text(json.dumps(stamps))
    redo = run_bootstrap()
    assert redo.returncode == 0, redo.stderr
    assert 'installing the raapwaste distribution' in redo.stderr
    assert 'building raapwaste_msgs' not in redo.stderr
    assert 'project' in json.loads(stamps_path.read_text())
