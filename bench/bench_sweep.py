"""The paper's full grid in headless mode, and its wall time on this machine.

Usage: python -m bench.bench_sweep [--quick] [--seeds 1] [--workers 0] [--out DIR] [--json]
                                   [--gripper vacuum|finger]
       python -m bench.bench_sweep --compare-graph [--compare-robots ur5e delta]
                                   [--seeds 1 2 3] [--duration-s 120] [--gripper ...]

Grid: UR5e and delta (the vacuum cup, ``--gripper finger`` the two fingers), FIFO and SPT,
PR 5, 10, 15, 20, 25, 30/min, 600 s of sim time each (``--quick``: 60 s), one process per
trial, ``os.cpu_count()`` at a time. Prints the
ST/SR/GS table and the grid's wall time; target: the full grid under 10 minutes.

``--compare-graph``: the same trials (``--compare-robots``, SPT, PR 20/min, ``--seeds``,
``--duration-s``) headless and through the full node graph (``raapwaste run`` at the sweep's
graph real-time factor, one trial at a time; headless planning then costs that factor x its
wall time in sim time, as in the graph), and whether the two agree
(``raapwaste_launch.sweep_stats.paired``): per pair (same robot and seed) the differences of
ST, SR and GS against the pair's counting noise; per robot the mean difference against its
standard error from the spread across seeds, with a verdict.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

from raapwaste_launch.sweep import GRAPH_REAL_TIME_FACTOR, SweepConfig, sweep
from raapwaste_launch.sweep_stats import paired
from raapwaste_launch.trial import GRIPPERS

TARGET_WALL_S = 600.0
GRID_SEEDS = (1,)
COMPARE_SEEDS = (1, 2, 3)
Z = 2.0
"""Verdicts: a difference within Z standard errors (or Z x counting noise) is noise."""


def grid(args: argparse.Namespace, out: str) -> SweepConfig:
    return SweepConfig(robots=('ur5e', 'delta'), gripper=args.gripper, rules=('FIFO', 'SPT'),
                       placement_rates_per_min=(5.0, 10.0, 15.0, 20.0, 25.0, 30.0),
                       seeds=tuple(args.seeds or GRID_SEEDS),
                       duration_s=60.0 if args.quick else 600.0,
                       mode='headless', workers=args.workers,
                       planning_time_scale=(1.0 if args.planning_time_scale is None
                                            else args.planning_time_scale), output_dir=out)


def compare(args: argparse.Namespace, out: str) -> dict[str, Any]:
    """Headless and graph trials of the same cells and seeds; their paired agreement."""
    # Headless planning costs the sim time it costs in the graph: its wall time x the graph's
    # real-time factor.
    scale = (GRAPH_REAL_TIME_FACTOR if args.planning_time_scale is None
             else args.planning_time_scale)
    base = SweepConfig(robots=tuple(args.compare_robots), gripper=args.gripper, rules=('SPT',),
                       placement_rates_per_min=(20.0,),
                       seeds=tuple(args.seeds or COMPARE_SEEDS), duration_s=args.duration_s,
                       workers=args.workers, planning_time_scale=scale)
    rows: dict[str, list[dict[str, Any]]] = {'headless': [], 'graph': []}
    walls = {}
    for mode in ('headless', 'graph'):
        config = replace(base, mode=mode, output_dir=str(Path(out) / mode))
        walls[mode] = sweep(config, sys.stderr, on_row=rows[mode].append)['wall_s']
    return {'headless': rows['headless'], 'graph': rows['graph'], 'wall_s': walls,
            'z': Z, **paired(rows['headless'], rows['graph'], z=Z)}


def compare_table(result: dict[str, Any]) -> str:
    """The per-pair and per-robot lines of :func:`compare` (a = headless, b = graph)."""
    def ok(flag: bool) -> str:
        return 'within noise' if flag else 'NOT within noise'

    lines = [f"per pair (same seed), headless - graph; noise = both trials' counting noise "
             f"(verdict: |diff| <= {Z:g} x noise)",
             f"{'robot':<7}{'seed':>5}{'ST h':>7}{'ST g':>7}{'diff':>7}{'noise':>7}"
             f"{'SR h':>7}{'SR g':>7}{'diff':>7}{'noise':>7}{'GS h':>7}{'GS g':>7}  verdict"]
    for p in result['pairs']:
        lines.append(
            f"{p['robot']:<7}{p['seed']:>5}{p['st_per_min_a']:>7.2f}{p['st_per_min_b']:>7.2f}"
            f"{p['st_per_min_diff']:>+7.2f}{p['st_noise']:>7.2f}{p['sr_pct_a']:>7.1f}"
            f"{p['sr_pct_b']:>7.1f}{p['sr_pct_diff']:>+7.1f}{p['sr_noise']:>7.1f}"
            f"{p['gs_pct_a']:>7.1f}{p['gs_pct_b']:>7.1f}  {ok(p['within_noise'])}")
    lines += [f"per robot over seeds: mean diff, sd across seeds (headless / graph / of the "
              f"diffs), se of the mean diff (verdict: |mean diff| <= {Z:g} x se)",
              f"{'robot':<7}{'n':>3}  {'ST diff':>8} {'sd h/g/diff':>17} {'se':>6}  "
              f"{'SR diff':>8} {'sd h/g/diff':>17} {'se':>6}  verdict"]
    def fmt(v: float) -> str:
        return f'{v:5.2f}' if v == v else '    -'  # NaN (one seed): no spread

    for c in result['cells']:
        parts = [f"{c['robot']:<7}{c['n']:>3}"]
        for name in ('st_per_min', 'sr_pct'):
            parts.append(f"  {c[f'{name}_diff']:>+8.2f} {fmt(c[f'{name}_sd_a'])}/"
                         f"{fmt(c[f'{name}_sd_b'])}/{fmt(c[f'{name}_sd_diff'])} "
                         f"{c[f'{name}_se']:>6.2f}")
        lines.append(''.join(parts) + f'  {ok(c["within_noise"])}')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='60 s trials instead of 600 s')
    parser.add_argument('--seeds', nargs='+', type=int,
                        help=f'default {list(GRID_SEEDS)} (grid), {list(COMPARE_SEEDS)} '
                             '(--compare-graph)')
    parser.add_argument('--workers', type=int, default=0, help='0 = os.cpu_count()')
    parser.add_argument('--gripper', default='vacuum', choices=GRIPPERS)
    parser.add_argument('--planning-time-scale', type=float,
                        help='headless: sim s per wall s of planning (default 1; '
                             f'--compare-graph: {GRAPH_REAL_TIME_FACTOR:g}, the graph\'s factor)')
    parser.add_argument('--out', default='', help='output folder (default: a temp folder)')
    parser.add_argument('--compare-graph', action='store_true')
    parser.add_argument('--compare-robots', nargs='+', default=['ur5e', 'delta'],
                        choices=('ur5e', 'delta', 'gantry'))
    parser.add_argument('--duration-s', type=float, default=120.0,
                        help='sim s of each --compare-graph trial')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix='raapwaste-bench-sweep-')
    stream = sys.stderr if args.json else sys.stdout
    if args.compare_graph:
        result = compare(args, out)
        print(f"headless vs full graph, SPT, PR 20/min, {args.duration_s:g} s sim per trial: "
              f"wall {result['wall_s']['headless']:.0f} s headless, "
              f"{result['wall_s']['graph']:.0f} s graph\n{compare_table(result)}", file=stream)
        if args.json:
            print(json.dumps(result, sort_keys=True))
        return 0
    summary = sweep(grid(args, out), stream)
    summary['target_wall_s'] = TARGET_WALL_S
    summary['cpu_count'] = os.cpu_count()
    verdict = 'met' if summary['wall_s'] < TARGET_WALL_S else 'MISSED'
    print(f"grid wall time {summary['wall_s']:.0f} s on {os.cpu_count()} CPUs "
          f"({summary['trials']} trials x {summary['duration_s']:g} s sim): target "
          f"< {TARGET_WALL_S:.0f} s {verdict}" + (' (quick grid)' if args.quick else ''),
          file=stream)
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 1 if summary['failed'] else 0


if __name__ == '__main__':
    sys.exit(main())
