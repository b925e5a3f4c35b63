"""Progress: plain periodic lines off a terminal, a bar on one, the run's bar fed by the
metrics node's lines, and the bootstrap's pip step counted from pip's own lines."""

from __future__ import annotations

import importlib.util
import io
import sys
from pathlib import Path

from raapwaste_launch.progress import LineSink, ProgressReport
from raapwaste_launch.trial import progress_hook

REPO = Path(__file__).resolve().parents[2]


def test_off_a_terminal_a_plain_line_every_tenth_and_at_the_end() -> None:
    stream = io.StringIO()
    progress = ProgressReport(60.0, 'trial', 's sim', stream)
    assert not progress.is_bar
    for t in range(1, 61):
        progress.update_to(float(t), f'ST {t / 10:.1f}/min')
    progress.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 10  # 6, 12, ..., 54 s, and the last at 60 s
    assert lines[0].startswith('trial: 6/60 s sim (10 %)') and 'ETA' in lines[0]
    assert lines[-1].startswith('trial: 60/60 s sim (100 %)') and 'ST 6.0/min' in lines[-1]
    assert '\r' not in stream.getvalue()


def test_a_jump_over_several_steps_prints_one_line() -> None:
    stream = io.StringIO()
    progress = ProgressReport(100, 'sweep', 'trials', stream)
    progress.update_to(47)
    progress.update_to(49)
    progress.update_to(50)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith('sweep: 47/100 trials') and lines[1].startswith('sweep: 50/100')


def test_on_a_terminal_a_bar_and_lines_above_it() -> None:
    stream = io.StringIO()
    progress = ProgressReport(4, 'sweep', 'trials', stream, terminal=True)
    assert progress.is_bar
    sink = LineSink(progress, terminal=True)
    progress.advance(1, 'ur5e spt PR 20 seed 1: ST 8.0 SR 50 %')
    sink.write('[raapwaste_sim] [INFO] sim running\n')
    progress.advance(1)
    progress.close()
    text = stream.getvalue()
    assert '\r' in text and '2/4 trials' in text and 'ur5e spt PR 20' in text
    assert '[raapwaste_sim] [INFO] sim running\n' in text


def test_the_run_bar_follows_the_metrics_node_and_takes_its_lines_only_on_a_bar() -> None:
    line = '[INFO] 30 of 600 s: 10 spawned, 4 sorted, 2 on the belt; ST 8.0/min, SR 50.0 %'
    plain = ProgressReport(600, 'trial', 's sim', io.StringIO())
    hook = progress_hook(plain)
    assert hook('raapwaste_metrics', line) is False  # printed by the launcher as it is
    assert plain.done == 30.0
    assert hook('raapwaste_sim', line) is False and plain.done == 30.0
    bar = ProgressReport(600, 'trial', 's sim', io.StringIO(), terminal=True)
    hook = progress_hook(bar)
    assert hook('raapwaste_metrics', line) is True
    assert hook('raapwaste_metrics', '[INFO] trial over at 600.0 s: ST 8.00/min, SR 50.0 %, '
                'GS 100.0 %') is False
    assert bar.done == 600.0
    bar.close()


def _bootstrap_module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location('bootstrap', REPO / 'tools' / 'bootstrap.py')
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules['bootstrap'] = module
    spec.loader.exec_module(module)
    return module


def test_the_pip_step_counts_each_requirement_once_from_pips_lines() -> None:
    bootstrap = _bootstrap_module()
    stream = io.StringIO()
    progress = bootstrap.PipProgress(4, stream, step=2)
    for text in ('Collecting numpy==2.4.6 (from -r requirements.lock (line 9))',
                 '  Downloading numpy-2.4.6.whl (16 MB)',
                 'Collecting numpy==2.4.6',
                 'Requirement already satisfied: pyyaml==6.0.4 in ./.venv/lib',
                 'Collecting tqdm==4.70.2',
                 'Collecting zict==3.0.0',
                 'Installing collected packages: numpy, tqdm, zict'):
        progress.line(text)
    progress.close()
    assert progress.done == 4
    assert bootstrap.requirement_count(REPO / 'requirements.lock') > 100


def test_the_pip_step_writes_plain_lines_to_stderr_off_a_terminal(capsys) -> None:  # type: ignore[no-untyped-def]
    bootstrap = _bootstrap_module()
    progress = bootstrap.PipProgress(4, io.StringIO(), step=2)
    for name in ('a', 'b', 'c', 'd'):
        progress.line(f'Collecting {name}==1.0')
    progress.line('Installing collected packages: a, b, c, d')
    err = capsys.readouterr().err.splitlines()
    assert err == ['[setup] pip: 2/4 requirements resolved',
                   '[setup] pip: 4/4 requirements resolved',
                   '[setup] installing 4 wheels (the last stage)']
