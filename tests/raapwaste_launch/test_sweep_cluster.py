"""Sweeps on a Dask distributed cluster: a real scheduler and two workers on loopback, started
here; the CSV equals the local process pool's for the same seeds, a worker killed mid-grid
changes nothing, failed trials are retried once and reported, and a re-run resumes."""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest

from raapwaste_launch.sweep import SweepConfig, sweep
from raapwaste_launch.sweep_runner import PoolBackend, loopback_cluster, run_trials
from raapwaste_launch.sweep_stats import read_csv
from raapwaste_launch.trial import TrialOptions

# Wall-clock columns: how long the trial took here, not what it measured.
WALL_COLUMNS = ('wall_s', 'real_time_factor')


@pytest.fixture
def cluster() -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A scheduler and two one-thread workers, each its own process, on 127.0.0.1 only."""
    with loopback_cluster(2) as started:
        yield started


def _grid(out: Path, cluster: str = '') -> SweepConfig:
    return SweepConfig(robots=('delta',), rules=('SPT',), placement_rates_per_min=(20.0, 30.0),
                       seeds=(1, 2), duration_s=8.0, workers=2, planning_time_scale=0.0,
                       output_dir=str(out), cluster=cluster)


def _results(path: Path) -> list[dict[str, Any]]:
    return [{k: v for k, v in row.items() if k not in WALL_COLUMNS} for row in read_csv(path)]


@pytest.mark.slow
def test_the_cluster_csv_equals_the_pools_and_a_killed_worker_changes_nothing(
        tmp_path: Path, cluster: tuple[str, list[subprocess.Popen[bytes]]]) -> None:
    address, workers = cluster
    pool = sweep(_grid(tmp_path / 'pool'))
    assert pool['failed'] == 0 and pool['trials'] == 4
    expected = _results(tmp_path / 'pool' / 'sweep.csv')
    assert all(row['error'] == '' for row in expected)

    killed: list[int] = []

    def kill_one_worker(_row: Mapping[str, Any]) -> None:
        if not killed:  # after the first trial: the other worker is mid-trial or idle
            os.killpg(workers[1].pid, signal.SIGKILL)
            killed.append(workers[1].pid)

    streamed: list[int] = []

    def count_csv_rows(_row: Mapping[str, Any]) -> None:
        streamed.append(len(read_csv(tmp_path / 'cluster' / 'sweep.csv')))
        kill_one_worker(_row)

    summary = sweep(_grid(tmp_path / 'cluster', address), on_row=count_csv_rows)
    assert killed and workers[1].wait(timeout=30) == -signal.SIGKILL
    assert summary['failed'] == 0 and summary['trials'] == 4
    assert streamed == [1, 2, 3, 4]  # each row is in the CSV as soon as its trial finished
    assert _results(tmp_path / 'cluster' / 'sweep.csv') == expected

    again = sweep(_grid(tmp_path / 'cluster', address))  # resume: nothing left to run
    assert (again['ran'], again['resumed'], again['trials']) == (0, 4, 4)
    assert _results(tmp_path / 'cluster' / 'sweep.csv') == expected


def _flaky_trial(options: Mapping[str, Any], _scale: float) -> dict[str, Any]:
    """Fails on a marker file's first sight, then works; 'never' always fails."""
    marker = Path(str(options['report_dir']))
    if options['rule'] == 'never' or not marker.exists():
        marker.touch()
        raise RuntimeError(f'trial {options["seed"]} failed')
    return {'robot': options['robot'], 'seed': options['seed'], 'error': ''}


def test_a_failed_trial_is_retried_once_then_reported(tmp_path: Path) -> None:
    trials = [TrialOptions(seed=1, report_dir=str(tmp_path / 'a')),
              TrialOptions(seed=2, rule='never', report_dir=str(tmp_path / 'b'))]
    retried: list[int] = []
    backend = PoolBackend(1)
    try:
        rows = list(run_trials(backend, _flaky_trial, trials, 0.0,
                               lambda options, error: retried.append(options.seed)))
    finally:
        backend.close()
    by_seed = {int(row['seed']): row for row in rows}
    assert sorted(retried) == [1, 2] and len(rows) == 2
    assert by_seed[1]['error'] == ''
    assert by_seed[2]['error'].startswith('failed 2 times; last: worker lost: RuntimeError')


def test_a_rerun_skips_the_trials_already_in_the_csv(tmp_path: Path) -> None:
    config = SweepConfig(robots=('delta',), rules=('SPT',), placement_rates_per_min=(20.0,),
                         seeds=(1,), duration_s=4.0, workers=1, planning_time_scale=0.0,
                         output_dir=str(tmp_path))
    first = sweep(config)
    assert (first['ran'], first['resumed']) == (1, 0)
    wider = SweepConfig(**{**config.__dict__, 'seeds': (1, 2)})
    second = sweep(wider)
    assert (second['ran'], second['resumed'], second['trials']) == (1, 1, 2)
    assert [r['seed'] for r in read_csv(tmp_path / 'sweep.csv')] == [1, 2]
