"""The paper's full grid in headless mode, and its wall time on this machine.

Usage: python -m bench.bench_sweep [--quick] [--seeds 1] [--workers 0] [--out DIR] [--json]
       python -m bench.bench_sweep --compare-graph [--compare-robot delta] [--duration-s 60]

Grid: UR5e and delta (vacuum), FIFO and SPT, PR 5, 10, 15, 20, 25, 30/min, 600 s of sim time
each (``--quick``: 60 s), one process per trial, ``os.cpu_count()`` at a time. Prints the
ST/SR/GS table and the grid's wall time; target: the full grid under 10 minutes.

``--compare-graph``: the same seeds headless and through the full node graph (``raapwaste
run``, real-time factor 0), one cell (``--compare-robot``, SPT, PR 20/min), and whether the
two agree within their counting noise (``raapwaste_launch.sweep_stats.agreement``).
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

from raapwaste_launch.sweep import SweepConfig, sweep
from raapwaste_launch.sweep_stats import agreement

TARGET_WALL_S = 600.0


def grid(args: argparse.Namespace, out: str) -> SweepConfig:
    return SweepConfig(robots=('ur5e', 'delta'), gripper='vacuum', rules=('FIFO', 'SPT'),
                       placement_rates_per_min=(5.0, 10.0, 15.0, 20.0, 25.0, 30.0),
                       seeds=tuple(args.seeds), duration_s=60.0 if args.quick else 600.0,
                       mode='headless', workers=args.workers,
                       planning_time_scale=args.planning_time_scale, output_dir=out)


def compare(args: argparse.Namespace, out: str) -> dict[str, Any]:
    """Headless and graph trials of one cell on the same seeds; their agreement."""
    base = SweepConfig(robots=(args.compare_robot,), rules=('SPT',),
                       placement_rates_per_min=(20.0,), seeds=tuple(args.seeds),
                       duration_s=args.duration_s, workers=args.workers,
                       planning_time_scale=args.planning_time_scale)
    rows: dict[str, list[dict[str, Any]]] = {'headless': [], 'graph': []}
    for mode in ('headless', 'graph'):
        config = replace(base, mode=mode, output_dir=str(Path(out) / mode))
        sweep(config, sys.stderr, on_row=rows[mode].append)
    return {'headless': rows['headless'], 'graph': rows['graph'],
            'agreement': agreement(rows['headless'], rows['graph'])}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='60 s trials instead of 600 s')
    parser.add_argument('--seeds', nargs='+', type=int, default=[1])
    parser.add_argument('--workers', type=int, default=0, help='0 = os.cpu_count()')
    parser.add_argument('--planning-time-scale', type=float, default=1.0)
    parser.add_argument('--out', default='', help='output folder (default: a temp folder)')
    parser.add_argument('--compare-graph', action='store_true')
    parser.add_argument('--compare-robot', default='delta', choices=('ur5e', 'delta', 'gantry'))
    parser.add_argument('--duration-s', type=float, default=60.0, help='--compare-graph trials')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix='raapwaste-bench-sweep-')
    stream = sys.stderr if args.json else sys.stdout
    if args.compare_graph:
        result = compare(args, out)
        for row in result['agreement']:
            print(f"{row['robot']} {row['rule']} PR {row['placement_rate_per_min']:g}: ST "
                  f"headless {row['st_a']:.2f} vs graph {row['st_b']:.2f} (±{row['st_se']:.2f})"
                  f", SR {row['sr_a']:.1f} vs {row['sr_b']:.1f} % (±{row['sr_se']:.1f}): "
                  f"{'within noise' if row['within_noise'] else 'NOT within noise'}",
                  file=stream)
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
