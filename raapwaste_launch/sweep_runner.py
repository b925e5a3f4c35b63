"""Running a sweep's trials somewhere: a local process pool or a Dask distributed cluster.

One loop (:func:`run_trials`) for both. Each trial is submitted once; a trial that failed (its
row carries an error) or whose worker was lost (the future raised: a killed or vanished
worker, a broken pool) is submitted once more, and if that fails too its row says why. No trial
is dropped: every trial submitted yields exactly one row.

The CSV grows as trials finish (:class:`CsvStream`), so a sweep that is interrupted keeps what
it ran, and a re-run of the same grid skips the trials already in the CSV without an error
(:func:`done_keys`): resume.

Dask: ``Client(address)`` connects to a running scheduler (``dask scheduler`` on one machine,
``dask worker tcp://HOST:8786 --nthreads 1`` on each: see the README). One thread a worker
process: a headless trial keeps py_trees' blackboard and pybullet's client per process.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from dataclasses import asdict
from pathlib import Path
from typing import Any, Protocol

from raapwaste_launch.sweep_stats import COLUMNS, failed_row, read_csv
from raapwaste_launch.trial import TrialOptions

TrialFunction = Callable[[Mapping[str, Any], float], dict[str, Any]]
TrialKey = tuple[str, str, str, float, int, float]
"""robot, gripper, rule, placement rate, seed, duration: a trial's identity in the CSV."""
ATTEMPTS = 2
"""A trial runs at most twice: once, and once more after a failure or a lost worker."""


def trial_key(row: Mapping[str, Any]) -> TrialKey:
    """A trial's identity in the CSV (rule in lower case, numbers as numbers)."""
    return (str(row['robot']), str(row['gripper']), str(row['rule']).lower(),
            float(row['placement_rate_per_min']), int(row['seed']), float(row['duration_s']))


class Backend(Protocol):
    """Where trials run: submit one, wait for some to finish, close."""

    name: str

    def submit(self, fn: TrialFunction, options: Mapping[str, Any],
               planning_time_scale: float) -> Any: ...

    def wait_any(self, futures: Iterable[Any]) -> set[Any]: ...

    def close(self) -> None: ...


class PoolBackend:
    """A local process pool (the default: no cluster needed)."""

    name = 'local process pool'

    def __init__(self, workers: int, initializer: Callable[[], None] | None = None) -> None:
        self.workers = workers
        self._initializer = initializer
        self._pool = ProcessPoolExecutor(max_workers=workers, initializer=initializer)

    def submit(self, fn: TrialFunction, options: Mapping[str, Any],
               planning_time_scale: float) -> Future[dict[str, Any]]:
        try:
            return self._pool.submit(fn, options, planning_time_scale)
        except RuntimeError:  # a worker died and broke the pool: a new pool for the retry
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             initializer=self._initializer)
            return self._pool.submit(fn, options, planning_time_scale)

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        done, _ = wait_futures(set(futures), return_when=FIRST_COMPLETED)
        return set(done)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskBackend:
    """A Dask distributed cluster at ``address`` (``tcp://HOST:8786``)."""

    name = 'Dask cluster'

    def __init__(self, address: str, timeout_s: float = 30.0) -> None:
        from distributed import Client

        self.address = address
        self._client = Client(address, timeout=timeout_s, set_as_default=False)
        self.workers = max(1, sum(w.get('nthreads', 1) for w in
                                  self._client.scheduler_info()['workers'].values()))

    def submit(self, fn: TrialFunction, options: Mapping[str, Any],
               planning_time_scale: float) -> Any:
        # pure=False: a retry of the same trial is a new task, not the failed one's result
        return self._client.submit(fn, dict(options), planning_time_scale, pure=False)

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        from distributed import wait

        with self._client.as_current():  # this client's futures, not a default client's
            return set(wait(list(futures), return_when='FIRST_COMPLETED').done)

    def close(self) -> None:
        self._client.close()


def run_trials(backend: Backend, fn: TrialFunction, trials: Sequence[TrialOptions],
               planning_time_scale: float,
               on_retry: Callable[[TrialOptions, str], None] | None = None,
               ) -> Iterator[dict[str, Any]]:
    """Yield one row per trial as each finishes, retrying a failed or lost one once."""
    pending: dict[Any, tuple[TrialOptions, int, float]] = {}

    def submit(options: TrialOptions, attempt: int) -> None:
        future = backend.submit(fn, asdict(options), planning_time_scale)
        pending[future] = (options, attempt, time.perf_counter())

    for options in trials:
        submit(options, 1)
    while pending:
        for future in backend.wait_any(pending):
            options, attempt, t0 = pending.pop(future)
            try:
                row = future.result()
                error = str(row.get('error') or '')
            except Exception as exc:  # noqa: BLE001 - a lost worker, a broken pool: retried
                row, error = None, f'worker lost: {exc!r}'
            if error and attempt < ATTEMPTS:
                if on_retry is not None:
                    on_retry(options, error)
                submit(options, attempt + 1)
                continue
            if row is None:
                row = failed_row(asdict(options), 'headless', time.perf_counter() - t0, error)
            if error:
                row['error'] = f'failed {attempt} times; last: {error}'
            yield row


class CsvStream:
    """The sweep's CSV, one row appended (and flushed) as each trial finishes."""

    def __init__(self, path: Path) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        fresh = not path.exists() or path.stat().st_size == 0
        self._handle = path.open('a', newline='')
        self._writer = csv.DictWriter(self._handle, fieldnames=COLUMNS)
        if fresh:
            self._writer.writeheader()
            self._handle.flush()

    def append(self, row: Mapping[str, Any]) -> None:
        self._writer.writerow({k: row.get(k, '') for k in COLUMNS})
        self._handle.flush()

    def close(self) -> None:
        self._handle.close()


def done_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of an earlier run of the sweep that ran without an error (resume keeps them;
    failed ones run again)."""
    if not path.exists() or path.stat().st_size == 0:
        return []
    with path.open(newline='') as handle:
        header = next(csv.reader(handle), [])
    if list(header) != list(COLUMNS):
        raise ValueError(f'{path}: its columns are not this version\'s sweep CSV '
                         f'({len(header)} vs {len(COLUMNS)}); give --out another folder')
    return [r for r in read_csv(path) if not r['error']
            and not math.isnan(float(r['st_per_min']))]


def done_keys(rows: Iterable[Mapping[str, Any]]) -> set[TrialKey]:
    return {trial_key(r) for r in rows}


@contextlib.contextmanager
def loopback_cluster(workers: int = 2, timeout_s: float = 300.0
                     ) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A Dask scheduler and ``workers`` one-thread workers on 127.0.0.1, each its own process
    (for tests and benchmarks: the address, and the worker processes to kill); all are killed
    on leaving."""
    from distributed import Client

    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        port = int(sock.getsockname()[1])
    address = f'tcp://127.0.0.1:{port}'

    def start(args: list[str]) -> subprocess.Popen[bytes]:
        return subprocess.Popen([sys.executable, '-m', *args], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)

    processes = [start(['distributed.cli.dask_scheduler', '--host', '127.0.0.1', '--port',
                        str(port), '--no-dashboard'])]
    pool = [start(['distributed.cli.dask_worker', address, '--nthreads', '1', '--host',
                   '127.0.0.1', '--no-dashboard', '--no-nanny', '--name', f'worker-{i}'])
            for i in range(workers)]
    processes += pool
    try:
        with Client(address, timeout=timeout_s, set_as_default=False) as client:
            client.wait_for_workers(workers, timeout=timeout_s)
        yield address, pool
    finally:
        for proc in reversed(processes):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
