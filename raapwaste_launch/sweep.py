"""``raapwaste sweep``: a grid of trials, robots x rules x placement rates x seeds.

    raapwaste sweep [--config config/sweep.yaml] [--robots ur5e delta] [--rules FIFO SPT]
                    [--placement-rates 5 10 ...] [--seeds 1 2] [--duration-s 600]
                    [--mode headless|graph] [--workers N] [--out DIR] [--json]
                    [--cluster tcp://HOST:8786]

``--mode headless`` (default) runs each trial in one process without DDS
(:mod:`raapwaste_launch.headless`), ``--workers`` of them at a time (a process pool,
``os.cpu_count()`` by default). ``--mode graph`` runs the full node graph
(:func:`raapwaste_launch.trial.run_trial`, real-time factor 2), one trial at a time. A progress
line on stderr; into the output folder: ``sweep.csv`` (one row per trial, with the clairvoyant
bound of its stream and the efficiency), ``st_vs_pr.png`` and ``sr_vs_pr.png`` (the paper's
Figures 7 and 8), ``efficiency_vs_pr.png`` and ``summary.json``. With ``--json`` that summary
is the only thing on stdout. ``--cluster tcp://HOST:8786`` runs the headless trials on a Dask
distributed cluster instead (:mod:`raapwaste_launch.sweep_runner`): rows stream into the CSV as
trials finish, a failed or lost trial is retried once, and a re-run skips the trials already in
the CSV. Values come from the config file's ``raapwaste_sweep:
ros__parameters:``, then the options.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import IO, Any

import yaml

from raapwaste_launch.progress import ProgressReport
from raapwaste_launch.sweep_runner import (
    Backend,
    CsvStream,
    DaskBackend,
    PoolBackend,
    done_keys,
    done_rows,
    run_trials,
    trial_key,
)
from raapwaste_launch.sweep_stats import cells, failed_row, row_from_report, table, write_csv
from raapwaste_launch.trial import GRIPPERS, REPO, ROBOTS, TrialOptions, check_line
from raapwaste_runtime.quiet import VERBOSE_ENV, verbose
from raapwaste_runtime.scoped import environment

DEFAULT_CONFIG = REPO / 'config' / 'sweep.yaml'
SECTION = 'raapwaste_sweep'
MODES = ('headless', 'graph')


@dataclass(frozen=True)
class SweepConfig:
    """The grid and how to run it."""

    robots: tuple[str, ...] = ('ur5e', 'delta')
    gripper: str = 'vacuum'
    rules: tuple[str, ...] = ('FIFO', 'SPT')
    placement_rates_per_min: tuple[float, ...] = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
    seeds: tuple[int, ...] = (1,)
    duration_s: float = 600.0
    mode: str = 'headless'
    workers: int = 0
    planning_time_scale: float = 1.0
    output_dir: str = 'runs/sweep'
    cluster: str = ''
    """A Dask scheduler's address (tcp://HOST:8786) to run the headless trials on; '' = a
    local process pool."""

    def check(self) -> None:
        """Raises ValueError naming the bad value and what is allowed."""
        if not self.robots:
            raise ValueError(f'robots: at least one of {list(ROBOTS)} (or a line: ur5e,ur5e)')
        for robot in self.robots:
            check_line('robots', robot)
        if self.gripper not in GRIPPERS:
            raise ValueError(f'gripper {self.gripper!r}: one of {list(GRIPPERS)}')
        if not self.rules:
            raise ValueError('rules: at least one rule (FIFO, SPT, LIFO, SSPT, LPT, SD, LD, '
                             'SLACK, LOOKAHEAD)')
        if not self.placement_rates_per_min or not all(
                0 < pr <= 120 for pr in self.placement_rates_per_min):
            raise ValueError(f'placement_rates_per_min {list(self.placement_rates_per_min)}: '
                             'each in (0, 120] objects/min')
        if not self.seeds or any(not 0 <= s < 2**31 for s in self.seeds):
            raise ValueError(f'seeds {list(self.seeds)}: each in [0, 2^31)')
        if not self.duration_s > 0:
            raise ValueError(f'duration_s {self.duration_s}: must be > 0 s')
        if self.mode not in MODES:
            raise ValueError(f'mode {self.mode!r}: one of {list(MODES)}')
        if not 0 <= self.workers <= 256:
            raise ValueError(f'workers {self.workers}: in [0, 256] (0 = os.cpu_count())')
        if not self.planning_time_scale >= 0:
            raise ValueError(f'planning_time_scale {self.planning_time_scale}: must be >= 0')
        if self.cluster and not self.cluster.startswith(('tcp://', 'tls://')):
            raise ValueError(f'cluster {self.cluster!r}: a Dask scheduler address, '
                             'tcp://HOST:PORT or tls://HOST:PORT')
        if self.cluster and self.mode != 'headless':
            raise ValueError(f'cluster {self.cluster!r}: runs headless trials only (mode '
                             f'{self.mode!r})')

    @property
    def worker_count(self) -> int:
        return self.workers or os.cpu_count() or 1

    def trials(self) -> list[TrialOptions]:
        """Every trial of the grid (robot, rule, PR, seed order)."""
        # Rule names in lower case: the scheduler node's parameter choices are (get_rule is not).
        return [TrialOptions(robot=robot, gripper=self.gripper, rule=rule.lower(),
                             placement_rate_per_min=float(pr), duration_s=self.duration_s,
                             seed=int(seed), real_time_factor=0.0)
                for robot in self.robots for rule in self.rules
                for pr in self.placement_rates_per_min for seed in self.seeds]


def load_config(path: Path | None) -> dict[str, Any]:
    """The ``raapwaste_sweep: ros__parameters:`` values of a YAML file ({} for None)."""
    if path is None:
        return {}
    try:
        content = yaml.safe_load(path.read_text()) or {}
        values = content[SECTION]['ros__parameters']
    except (OSError, yaml.YAMLError, KeyError, TypeError) as err:
        raise ValueError(f'{path}: needs a {SECTION}: ros__parameters: section ({err})') from err
    known = {f for f in SweepConfig.__dataclass_fields__}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f'{path}: unknown sweep parameters {unknown}; known: {sorted(known)}')
    return dict(values)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='raapwaste sweep', description=__doc__.split('\n')[0])
    parser.add_argument('--config', default=None,
                        help=f'sweep parameter file (default {DEFAULT_CONFIG.relative_to(REPO)}'
                             ' if it exists)')
    parser.add_argument('--robots', nargs='+',
                        help=f'each one of {", ".join(ROBOTS)}, or a line of them joined by '
                             'commas, upstream first (ur5e,ur5e)')
    parser.add_argument('--gripper', choices=GRIPPERS)
    parser.add_argument('--rules', nargs='+')
    parser.add_argument('--placement-rates', nargs='+', type=float, dest='placement_rates',
                        help='objects/min')
    parser.add_argument('--seeds', nargs='+', type=int)
    parser.add_argument('--duration-s', type=float, help='sim seconds per trial')
    parser.add_argument('--mode', choices=MODES)
    parser.add_argument('--workers', type=int, help='parallel headless trials (0 = cpu count)')
    parser.add_argument('--planning-time-scale', type=float,
                        help='headless: sim s per wall s of planning (0 = instant)')
    parser.add_argument('--out', help='output folder')
    parser.add_argument('--cluster', metavar='tcp://HOST:8786',
                        help='run the headless trials on this Dask scheduler\'s workers '
                             '(default: a local process pool)')
    parser.add_argument('--json', action='store_true', help='print one JSON summary on stdout')
    parser.add_argument('--verbose', action='store_true',
                        help="show the libraries' own output (pybullet's banner and warnings)")
    return parser


def config_from_args(args: argparse.Namespace) -> SweepConfig:
    path = Path(args.config) if args.config else (
        DEFAULT_CONFIG if DEFAULT_CONFIG.exists() else None)
    values = load_config(path)
    for key, value in (('robots', args.robots), ('gripper', args.gripper),
                       ('rules', args.rules), ('placement_rates_per_min', args.placement_rates),
                       ('seeds', args.seeds), ('duration_s', args.duration_s),
                       ('mode', args.mode), ('workers', args.workers),
                       ('planning_time_scale', args.planning_time_scale),
                       ('output_dir', args.out), ('cluster', args.cluster)):
        if value is not None:
            values[key] = value
    for key in ('robots', 'rules', 'placement_rates_per_min', 'seeds'):
        if key in values:
            values[key] = tuple(values[key])
    config = SweepConfig(**values)
    config.check()
    return config


# -- running trials --------------------------------------------------------------------------

def _quiet_worker() -> None:
    """Pool initialiser: a worker's stdout is never the sweep's (that is the parent's, for
    --json): library chatter goes to /dev/null, or with --verbose to stderr."""
    if verbose():
        os.dup2(2, 1)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)


def headless_row(options: Mapping[str, Any], planning_time_scale: float) -> dict[str, Any]:
    """Run one headless trial (in a worker); its CSV row (errors become a row, not a raise)."""
    from raapwaste_launch.headless import run_headless_trial

    t0 = time.perf_counter()
    try:
        report = run_headless_trial(TrialOptions(**options), planning_time_scale)
    except Exception as err:  # noqa: BLE001 - one failed trial must not end the sweep
        traceback.print_exc()
        return failed_row(options, 'headless', time.perf_counter() - t0, repr(err))
    return row_from_report(report, time.perf_counter() - t0)


# What the full graph keeps up with on a loaded 2-core machine (bench/bench_trial.py measures
# the factor reached); the closed loop's DDS round trips make "as fast as possible" unbounded.
GRAPH_REAL_TIME_FACTOR = 2.0


def graph_row(options: TrialOptions, report_dir: Path) -> dict[str, Any]:
    """Run one full-graph trial (``run_trial``) at ``GRAPH_REAL_TIME_FACTOR``; its CSV row."""
    from raapwaste_launch.trial import run_trial
    from raapwaste_runtime.domains import hold_domain

    t0 = time.perf_counter()
    options = replace(options, real_time_factor=GRAPH_REAL_TIME_FACTOR,
                      report_dir=str(report_dir))
    # A ROS domain of its own (held, from the top: tests take them from the bottom), so another
    # graph on this machine cannot talk into the trial's; the nodes inherit the environment.
    # (Each node keeps discovery on the local host itself: run_node's default_discovery_env.)
    with hold_domain(range(101, 0, -1)) as domain, environment(ROS_DOMAIN_ID=str(domain)), \
            contextlib.redirect_stdout(sys.stderr):  # the nodes' logs; stdout stays for --json
        code = run_trial(options)
    wall_s = time.perf_counter() - t0
    path = report_dir / 'report.json'
    if code != 0 or not path.exists():
        return failed_row(asdict(options), 'graph', wall_s, f'exit {code}; no {path}')
    from raapwaste_launch.headless import add_seed_bound

    return row_from_report(add_seed_bound(path, options), wall_s)


def _label(row: Mapping[str, Any]) -> str:
    return (f"{row['robot']} {row['rule']} PR {row['placement_rate_per_min']:g} seed "
            f"{row['seed']}: " + (f"ST {row['st_per_min']:.1f} SR {row['sr_pct']:.0f} %"
                                  if not row['error'] else 'FAILED'))


def run_grid(config: SweepConfig, out_dir: Path | None = None,
             trials: Sequence[TrialOptions] | None = None,
             stream: IO[str] = sys.stderr) -> Iterator[dict[str, Any]]:
    """Yield each trial's row as it finishes (headless: a process pool or the Dask cluster,
    each failed or lost trial retried once; graph: in order)."""
    trials = config.trials() if trials is None else list(trials)
    if not trials:
        return
    if config.mode == 'graph':
        for options in trials:
            name = f'{options.robot}-{options.rule}-pr{options.placement_rate_per_min:g}-' \
                   f'seed{options.seed}'
            yield graph_row(options, (out_dir or Path(config.output_dir)) / 'trials' / name)
        return
    backend: Backend = (DaskBackend(config.cluster) if config.cluster else
                        PoolBackend(min(config.worker_count, len(trials)), _quiet_worker))
    # Longest first (many objects, the slower-planning arm), so no long trial runs alone at the
    # end while the other workers idle.
    order = sorted(trials, key=lambda t: (-t.placement_rate_per_min, t.robot != 'ur5e'))

    def retry(options: TrialOptions, error: str) -> None:
        print(f'\nretrying {options.robot} {options.rule} PR {options.placement_rate_per_min:g} '
              f'seed {options.seed} once: {error[:200]}', file=stream, flush=True)
    try:
        yield from run_trials(backend, headless_row, order, config.planning_time_scale, retry)
    finally:
        backend.close()


def sweep(config: SweepConfig, stream: IO[str] = sys.stderr,
          on_row: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Run the grid; write the CSV, the plots and ``summary.json``; return the summary."""
    from raapwaste_launch.sweep_plots import plot_cells

    out_dir = Path(config.output_dir)
    if not out_dir.is_absolute():
        out_dir = REPO / out_dir
    csv_path = out_dir / 'sweep.csv'
    # Resume: the trials of an earlier run already in the CSV (without an error) are kept and
    # not run again; the CSV is rewritten with them, and each new row is appended as it comes.
    earlier = done_rows(csv_path)
    grid = {trial_key(asdict(t)): t for t in config.trials()}
    rows: list[dict[str, Any]] = [r for r in earlier if trial_key(r) in grid]
    trials = [t for key, t in grid.items() if key not in done_keys(rows)]
    write_csv(rows, csv_path)
    workers = 1 if config.mode == 'graph' else min(config.worker_count, max(len(trials), 1))
    mode_text = ('headless (one process, no DDS)' if config.mode == 'headless'
                 else 'full graph (one process a node, DDS)')
    where = f'on the Dask cluster {config.cluster}' if config.cluster else f'{workers} at a time'
    print(f'RaapWaste sweep, {mode_text}: {len(trials)} trials of {config.duration_s:g} s sim '
          f'time, {where} -> {out_dir}' + (f' ({len(rows)} already in {csv_path.name}: '
                                          'skipped)' if rows else ''), file=stream, flush=True)
    progress = ProgressReport(max(len(trials), 1), 'sweep', 'trials', sys.stderr)
    t0 = time.perf_counter()
    csv_stream = CsvStream(csv_path)
    try:
        for row in run_grid(config, out_dir, trials, stream):
            rows.append(row)
            csv_stream.append(row)
            if on_row is not None:
                on_row(row)
            progress.advance(1, _label(row))
    finally:
        csv_stream.close()
        progress.close()
    wall_s = time.perf_counter() - t0
    rows.sort(key=lambda r: (r['robot'], r['rule'], r['placement_rate_per_min'], r['seed']))
    write_csv(rows, csv_path)
    cell_list = cells(rows)
    plots = plot_cells(cell_list, out_dir, mode_text)
    summary = {'mode': mode_text, 'trials': len(rows), 'ran': len(trials),
               'resumed': len(rows) - len(trials), 'cluster': config.cluster,
               'failed': sum(1 for r in rows if r['error']), 'wall_s': wall_s,
               'workers': workers, 'duration_s': config.duration_s, 'csv': str(csv_path),
               'plots': [str(p) for p in plots], 'cells': [c.as_dict() for c in cell_list],
               'config': asdict(config)}
    (out_dir / 'summary.json').write_text(json.dumps(summary, indent=2, sort_keys=True))
    print(f'{mode_text}: {len(rows)} trials in {wall_s:.1f} s wall\n{table(cell_list)}\n'
          f'csv: {csv_path}\nplots: {", ".join(str(p) for p in plots)}', file=stream,
          flush=True)
    return summary


def sweep_main(argv: Sequence[str]) -> int:
    """``raapwaste sweep ...``; the exit code (0 all trials ran, 1 some failed, 2 bad options)."""
    args = build_parser().parse_args(list(argv))
    try:
        config = config_from_args(args)
    except ValueError as err:
        print(f'error: sweep: {err}', file=sys.stderr)
        return 2
    with environment(**{VERBOSE_ENV: '1'}) if args.verbose else contextlib.nullcontext():
        summary = sweep(config, sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 1 if summary['failed'] else 0
