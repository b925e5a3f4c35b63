"""The tree passes the pinned linter and type checker (ruff and mypy, configured in
pyproject.toml): one style, checked."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_ruff_finds_nothing() -> None:
    done = subprocess.run([sys.executable, '-m', 'ruff', 'check', '--no-cache',
                           '--output-format', 'concise', str(REPO)],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_mypy_finds_nothing_in_the_cores() -> None:
    """runtime, robots, scheduler, executor and the sim, less their nodes and conversions
    (``[tool.mypy]`` in pyproject.toml)."""
    done = subprocess.run([sys.executable, '-m', 'mypy', '--no-incremental'],
                          capture_output=True, text=True, cwd=REPO, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
