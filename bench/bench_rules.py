"""Scheduling rules against the clairvoyant bound: per robot (in its default cell) and
placement rate, over seeds, each rule's ST, SR and efficiency (ST over the bound of the same
stream), headless trials.

Usage: python -m bench.bench_rules [--robots ur5e delta gantry] [--rates 20 30 60]
       [--seeds 1 2 3] [--duration-s 600] [--rules fifo spt slack lookahead] [--workers 2]
       [--out runs/bench_rules] [--json]

Targets (issue 14), per robot and rate, on the means over the seeds: the best new rule
(slack or lookahead) reaches >= 97 % of the bound; it beats SPT's ST by >= 10 % wherever SPT
is below 90 % of the bound; at PR 20 its SR does not fall when its ST rises over SPT's. Trials
run planning in no sim time (``planning_time_scale`` 0: reproducible, and the bound relaxes
planning time anyway). CPU-heavy: a 600 s trial takes minutes; the grid is the sweep's
(:func:`raapwaste_launch.sweep.run_grid`), its CSV written to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from raapwaste_launch.sweep import SweepConfig, run_grid
from raapwaste_launch.sweep_stats import Cell, cells, write_csv

NEW_RULES = ('slack', 'lookahead')
TARGET_EFFICIENCY = 0.97
SPT_WEAK = 0.90
TARGET_GAIN = 0.10


def verdicts(cell_list: Sequence[Cell]) -> list[dict[str, Any]]:
    """Per robot and rate: the bound, the best new rule and the three targets (None where a
    target does not apply or its rules did not run)."""
    out = []
    for robot, pr in sorted({(c.robot, c.placement_rate_per_min) for c in cell_list}):
        by_rule = {c.rule: c for c in cell_list
                   if (c.robot, c.placement_rate_per_min) == (robot, pr)}
        new = [by_rule[r] for r in NEW_RULES if r in by_rule]
        best = max(new, key=lambda c: c.st_mean, default=None)
        spt = by_rule.get('spt')
        row: dict[str, Any] = {'robot': robot, 'placement_rate_per_min': pr,
                               'bound_per_min': next(iter(by_rule.values())).bound_mean,
                               'best_new_rule': None if best is None else best.rule,
                               'efficiency_met': None, 'gain_over_spt': None,
                               'gain_met': None, 'sr_with_st_met': None}
        if best is not None:
            row['efficiency_met'] = best.efficiency_mean >= TARGET_EFFICIENCY
        if best is not None and spt is not None and spt.st_mean > 0:
            row['gain_over_spt'] = best.st_mean / spt.st_mean - 1.0
            if spt.efficiency_mean < SPT_WEAK:
                row['gain_met'] = row['gain_over_spt'] >= TARGET_GAIN
            if pr == 20.0 and best.st_mean > spt.st_mean:
                row['sr_with_st_met'] = best.sr_mean >= spt.sr_mean
        out.append(row)
    return out


def finite(value: Any) -> Any:
    """``value`` with NaN and infinities as None (strict JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite(v) for v in value]
    return value


def met_text(value: bool | None) -> str:
    """A target as the tables print it: met, NOT met, or - (not applicable)."""
    return '-' if value is None else ('met' if value else 'NOT met')


def table(cell_list: Sequence[Cell], rows: Sequence[dict[str, Any]]) -> str:
    lines = [f"{'robot':<7}{'PR':>4}{'rule':>11}{'n':>3}{'ST/min':>8}{'SR %':>7}{'bound':>8}"
             f"{'eff %':>7}"]
    for c in cell_list:
        lines.append(f'{c.robot:<7}{c.placement_rate_per_min:>4g}{c.rule:>11}{c.n:>3}'
                     f'{c.st_mean:>8.2f}{c.sr_mean:>7.1f}{c.bound_mean:>8.2f}'
                     f'{100.0 * c.efficiency_mean:>7.1f}')
    lines.append('')
    lines.append(f"{'robot':<7}{'PR':>4}{'best new':>10}{'>=97 %':>9}{'gain/SPT':>10}"
                 f"{'>=10 % (SPT<90 %)':>19}{'SR with ST':>12}")
    for r in rows:
        gain = r['gain_over_spt']
        lines.append(f"{r['robot']:<7}{r['placement_rate_per_min']:>4g}"
                     f"{str(r['best_new_rule']):>10}{met_text(r['efficiency_met']):>9}"
                     f"{'-' if gain is None else f'{100 * gain:+.1f} %':>10}"
                     f"{met_text(r['gain_met']):>19}{met_text(r['sr_with_st_met']):>12}")
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robots', nargs='+', default=['ur5e', 'delta', 'gantry'])
    parser.add_argument('--rates', nargs='+', type=float, default=[20.0, 30.0, 60.0])
    parser.add_argument('--seeds', nargs='+', type=int, default=[1, 2, 3])
    parser.add_argument('--duration-s', type=float, default=600.0)
    parser.add_argument('--rules', nargs='+', default=['fifo', 'spt', *NEW_RULES])
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--out', default='runs/bench_rules')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    config = SweepConfig(robots=tuple(args.robots), rules=tuple(args.rules),
                         placement_rates_per_min=tuple(args.rates), seeds=tuple(args.seeds),
                         duration_s=args.duration_s, workers=args.workers,
                         planning_time_scale=0.0, output_dir=args.out)
    config.check()
    t0 = time.perf_counter()
    rows = []
    for row in run_grid(config):
        rows.append(row)
        print(f"{row['robot']} {row['rule']} PR {row['placement_rate_per_min']:g} seed "
              f"{row['seed']}: ST {row['st_per_min']:.2f} bound {row['bound_per_min']:.2f}",
              file=sys.stderr, flush=True)
    out = Path(args.out)
    write_csv(sorted(rows, key=lambda r: (r['robot'], r['rule'], r['placement_rate_per_min'],
                                          r['seed'])), out / 'bench_rules.csv')
    cell_list = sorted(cells(rows), key=lambda c: (c.robot, c.placement_rate_per_min,
                                                   args.rules.index(c.rule)
                                                   if c.rule in args.rules else 99))
    targets = verdicts(cell_list)
    failed = sum(1 for r in rows if r['error'])
    if args.json:
        json.dump(finite({'cells': [c.as_dict() for c in cell_list], 'targets': targets,
                   'failed': failed, 'wall_s': time.perf_counter() - t0,
                   'config': {'robots': args.robots, 'rates': args.rates, 'seeds': args.seeds,
                              'duration_s': args.duration_s, 'rules': args.rules}}),
                  sys.stdout, allow_nan=False)
        print()
        return 0
    print(f'{len(rows)} trials of {args.duration_s:g} s, seeds {args.seeds}, '
          f'{failed} failed, {time.perf_counter() - t0:.0f} s wall')
    print(table(cell_list, targets))
    return 0


if __name__ == '__main__':
    sys.exit(main())
