"""Benchmark: what running a sweep's trials on a Dask cluster costs per trial, against the
local process pool.

Both run the same no-op trial (it returns its row at once) through the sweep's one loop
(:func:`raapwaste_launch.sweep_runner.run_trials`: submit, wait for any, retry), so the wall
time per trial is the scheduling overhead alone: pickling the trial, the hop to a worker and
back, the bookkeeping. The cluster is a scheduler and two one-thread workers started here on
loopback (or ``--cluster tcp://HOST:8786``: a running one). A real headless trial of 600 s of
sim time takes minutes, so an overhead of milliseconds is what matters.

Usage: python -m bench.bench_sweep_cluster [--trials 200] [--cluster tcp://HOST:8786] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Mapping, Sequence
from typing import Any

from raapwaste_launch.sweep_runner import (
    Backend,
    DaskBackend,
    PoolBackend,
    loopback_cluster,
    run_trials,
)
from raapwaste_launch.trial import TrialOptions


def noop_trial(options: Mapping[str, Any], _scale: float) -> dict[str, Any]:
    """A trial's row without the trial."""
    return {'robot': options['robot'], 'seed': options['seed'], 'error': ''}


def overhead_ms(backend: Backend, trials: int) -> dict[str, float]:
    grid = [TrialOptions(seed=i) for i in range(trials)]
    list(run_trials(backend, noop_trial, grid[:4], 0.0))  # warm: workers import the function
    t0 = time.perf_counter()
    rows = list(run_trials(backend, noop_trial, grid, 0.0))
    wall_s = time.perf_counter() - t0
    if len(rows) != trials or any(r['error'] for r in rows):
        raise RuntimeError(f'{backend.name}: {len(rows)} rows of {trials}, some failed')
    return {'trials': trials, 'wall_s': wall_s, 'per_trial_ms': 1e3 * wall_s / trials}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--trials', type=int, default=200)
    parser.add_argument('--cluster', default='', help='a running Dask scheduler (default: '
                                                      'start one and two workers on loopback)')
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args(argv)
    pool = PoolBackend(2)
    try:
        pool_figures = overhead_ms(pool, args.trials)
    finally:
        pool.close()
    with (contextlib.nullcontext((args.cluster, [])) if args.cluster
          else loopback_cluster(2)) as (address, _workers):
        dask = DaskBackend(address)
        try:
            dask_figures = overhead_ms(dask, args.trials)
        finally:
            dask.close()
    result = {'pool': pool_figures, 'dask': {**dask_figures, 'address': address},
              'ratio': dask_figures['per_trial_ms'] / pool_figures['per_trial_ms']}
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    print(f"{'backend':<24}{'trials':>8}{'wall s':>9}{'per trial ms':>14}")
    for name, figures in (('local process pool (2)', pool_figures),
                          ('Dask cluster (2 workers)', dask_figures)):
        print(f"{name:<24}{figures['trials']:>8}{figures['wall_s']:>9.2f}"
              f"{figures['per_trial_ms']:>14.2f}")
    print(f"cluster / pool: {result['ratio']:.1f} x the overhead per trial")
    return 0


if __name__ == '__main__':
    sys.exit(main())
