"""The trial's log is the cell's story: pybullet's C-level prints (its build banner,
``argv[0]=``, "No inertial data for link") are silenced at the file descriptors, and come back
with ``--verbose``."""

from __future__ import annotations

import os
import subprocess
import sys

NOISE = ('pybullet build time', 'argv[0]=', 'No inertial data for link')


def _headless(*extra: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != 'RAAPWASTE_VERBOSE'}
    return subprocess.run([sys.executable, '-m', 'raapwaste_launch', 'headless', '--duration-s',
                           '3', '--planning-time-scale', '0', *extra],
                          capture_output=True, text=True, timeout=300, env=env)


def test_a_headless_trial_prints_no_library_noise_and_plain_progress_lines() -> None:
    proc = _headless()
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout + proc.stderr
    assert not [n for n in NOISE if n in out], out
    assert 'trial: 3/3 s sim (100 %)' in proc.stdout  # not a terminal: plain lines
    assert 'result (headless' in proc.stdout


def test_verbose_lets_the_library_output_through() -> None:
    proc = _headless('--verbose')
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout + proc.stderr
    assert 'argv[0]=' in out and 'No inertial data for link' in out


def test_the_quiet_block_silences_c_level_writes_to_both_descriptors() -> None:
    code = ('import ctypes, os\n'
            'from raapwaste_runtime.quiet import c_output_quieted\n'
            'libc = ctypes.CDLL(None)\n'
            'with c_output_quieted():\n'
            '    libc.printf(b"buffered C noise\\n")\n'
            '    os.write(2, b"fd 2 noise\\n")\n'
            'print("after", flush=True)\n')
    env = {k: v for k, v in os.environ.items() if k != 'RAAPWASTE_VERBOSE'}
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == 'after\n' and proc.stderr == ''
