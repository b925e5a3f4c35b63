"""Lines of robots against one robot: ST, SR and double picks, headless trials over seeds.

Usage: python -m bench.bench_line [--pairs ur5e:20,60 delta:60,120] [--seeds 1 2 3]
       [--duration-s 600] [--rule spt] [--mode headless|graph] [--workers 2]
       [--out runs/bench_line] [--json]

Each pair ``robot:rates`` runs the robot alone and a line of two of it (``robot,robot``, the
second ``line.station_spacing_m`` downstream) at each rate, over the seeds. Targets (issue
15), on the means over the seeds:

- two UR5e at PR 20: SR >= 90 %;
- two deltas at PR 60: SR >= 95 %;
- ST at saturation (each pair's highest rate: pick one where even two robots cannot keep up)
  scales >= 1.8x from one robot to two;
- no piece grasped by two robots, in any trial.

Headless trials plan in no sim time (``planning_time_scale`` 0: reproducible). ``--mode
graph`` runs each trial as the whole node graph instead (one stack of processes per robot,
claims over DDS, the sim paced by its slowest node: planning takes its CPU time), one trial
at a time. CPU-heavy: a 600 s trial of a line takes minutes headless and about twenty
minutes as a graph on two cores; the CSV goes to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.bench_rules import finite, met_text
from raapwaste_launch.sweep import SweepConfig, run_grid
from raapwaste_launch.sweep_stats import Cell, cells, write_csv
from raapwaste_launch.trial import TrialOptions

SR_TARGETS = {('ur5e', 20.0): 90.0, ('delta', 60.0): 95.0}
"""(robot, PR) → the SR (%) two of the robot must reach."""
SCALING_TARGET = 1.8


def pairs_of(texts: Sequence[str]) -> dict[str, tuple[float, ...]]:
    """``['ur5e:20,60']`` → ``{'ur5e': (20.0, 60.0)}``."""
    out = {}
    for text in texts:
        robot, _, rates = text.partition(':')
        out[robot] = tuple(float(r) for r in rates.split(',') if r)
    return out


def verdicts(cell_list: Sequence[Cell], pairs: dict[str, tuple[float, ...]]
             ) -> list[dict[str, Any]]:
    """Per robot: the SR target of two of it (where one is set), and the scaling of ST from
    one to two at its highest rate."""
    by_key = {(c.robot, c.placement_rate_per_min): c for c in cell_list}
    out = []
    for robot, rates in pairs.items():
        line = f'{robot},{robot}'
        for pr in rates:
            one, two = by_key.get((robot, pr)), by_key.get((line, pr))
            if one is None or two is None:
                continue
            target = SR_TARGETS.get((robot, pr))
            row: dict[str, Any] = {
                'robot': robot, 'placement_rate_per_min': pr, 'st_one': one.st_mean,
                'st_two': two.st_mean, 'sr_one': one.sr_mean, 'sr_two': two.sr_mean,
                'scaling': two.st_mean / one.st_mean if one.st_mean > 0 else None,
                'sr_target_pct': target,
                'sr_met': None if target is None else two.sr_mean >= target,
                'scaling_met': None}
            if pr == max(rates) and row['scaling'] is not None:
                row['scaling_met'] = row['scaling'] >= SCALING_TARGET
            out.append(row)
    return out


def table(rows: Sequence[dict[str, Any]], picked_twice: int) -> str:
    lines = [f"{'robot':<7}{'PR':>5}{'ST one':>8}{'ST two':>8}{'x':>6}{'SR one':>8}"
             f"{'SR two':>8}{'SR target':>11}{'scaling>=1.8':>14}"]
    for r in rows:
        target = r['sr_target_pct']
        lines.append(f"{r['robot']:<7}{r['placement_rate_per_min']:>5g}{r['st_one']:>8.2f}"
                     f"{r['st_two']:>8.2f}{r['scaling'] or 0.0:>6.2f}{r['sr_one']:>8.1f}"
                     f"{r['sr_two']:>8.1f}"
                     f"{'-' if target is None else f'{target:g} ' + met_text(r['sr_met']):>11}"
                     f"{met_text(r['scaling_met']):>14}")
    lines.append(f'pieces grasped by two robots, all trials: {picked_twice} (target 0)')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--pairs', nargs='+', default=['ur5e:20,60', 'delta:60,120'],
                        help='robot:rates, each run alone and as a line of two')
    parser.add_argument('--seeds', nargs='+', type=int, default=[1, 2, 3])
    parser.add_argument('--duration-s', type=float, default=600.0)
    parser.add_argument('--rule', default='spt')
    parser.add_argument('--mode', choices=('headless', 'graph'), default='headless')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--out', default='runs/bench_line')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    pairs = pairs_of(args.pairs)
    trials = [TrialOptions(robot=robot, rule=args.rule, placement_rate_per_min=pr,
                           duration_s=args.duration_s, seed=seed, real_time_factor=0.0)
              for name, rates in pairs.items() for robot in (name, f'{name},{name}')
              for pr in rates for seed in args.seeds]
    for options in trials:
        options.check(graph=args.mode == 'graph')
    config = SweepConfig(robots=tuple(sorted({t.robot for t in trials})),
                         rules=(args.rule,), seeds=tuple(args.seeds),
                         duration_s=args.duration_s, mode=args.mode, workers=args.workers,
                         planning_time_scale=0.0, output_dir=args.out)
    t0 = time.perf_counter()
    rows = []
    for row in run_grid(config, trials=trials):
        rows.append(row)
        print(f"{row['robot']} PR {row['placement_rate_per_min']:g} seed {row['seed']}: "
              f"ST {row['st_per_min']:.2f} SR {row['sr_pct']:.1f} %", file=sys.stderr,
              flush=True)
    write_csv(sorted(rows, key=lambda r: (r['robot'], r['placement_rate_per_min'], r['seed'])),
              Path(args.out) / 'bench_line.csv')
    cell_list = sorted(cells(rows), key=lambda c: (c.robot, c.placement_rate_per_min))
    targets = verdicts(cell_list, pairs)
    picked_twice = sum(int(r['picked_twice']) for r in rows)
    failed = sum(1 for r in rows if r['error'])
    if args.json:
        json.dump(finite({'cells': [c.as_dict() for c in cell_list], 'targets': targets,
                           'picked_twice': picked_twice, 'failed': failed,
                           'wall_s': time.perf_counter() - t0,
                           'config': {'pairs': args.pairs, 'seeds': args.seeds,
                                      'duration_s': args.duration_s, 'rule': args.rule,
                                      'mode': args.mode}}),
                  sys.stdout, allow_nan=False)
        print()
        return 0
    print(f'{len(rows)} {args.mode} trials of {args.duration_s:g} s, seeds {args.seeds}, rule '
          f'{args.rule}, {failed} failed, {time.perf_counter() - t0:.0f} s wall')
    print(table(targets, picked_twice))
    return 0


if __name__ == '__main__':
    sys.exit(main())
