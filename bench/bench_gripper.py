"""The two-finger gripper against the vacuum cup on the same streams: GS, and ST's ratio.

Usage: python -m bench.bench_gripper [--robots ur5e delta] [--rates 10 20 30]
       [--seeds 1 2 3] [--duration-s 600] [--rule spt] [--planning-time-scale 0]
       [--workers 0] [--out DIR] [--json]

Both grippers run the same headless trials (robot x PR x seed, same rule), planning taking no
sim time by default, so the two streams are identical and the gripper is the only difference
(the fingers' closing and opening over the pre-shape margin, and their grasp height). Targets:
the finger's GS >= 95 % in every trial, and its ST within 15 % of the cup's, per robot and PR
over the seeds.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from collections import defaultdict
from dataclasses import replace
from pathlib import Path
from typing import Any

from raapwaste_launch.sweep import SweepConfig, sweep
from raapwaste_launch.trial import GRIPPERS

GS_TARGET_PCT = 95.0
ST_RATIO_TARGET = 0.85


def compare(rows: dict[str, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Per robot and PR: each gripper's mean ST, the finger's least GS, the ST ratio."""
    groups: dict[tuple[str, float], dict[str, list[dict[str, Any]]]] = defaultdict(
        lambda: {g: [] for g in GRIPPERS})
    for gripper, trials in rows.items():
        for r in trials:
            groups[(r['robot'], float(r['placement_rate_per_min']))][gripper].append(r)
    cells = []
    for (robot, rate), by in sorted(groups.items()):
        st = {g: sum(r['st_per_min'] for r in by[g]) / max(len(by[g]), 1) for g in GRIPPERS}
        gs_min = min((r['gs_pct'] for r in by['finger']), default=float('nan'))
        ratio = st['finger'] / st['vacuum'] if st['vacuum'] > 0 else float('nan')
        cells.append({'robot': robot, 'placement_rate_per_min': rate, 'seeds': len(by['finger']),
                      'st_vacuum_per_min': st['vacuum'], 'st_finger_per_min': st['finger'],
                      'st_ratio': ratio,
                      'gs_vacuum_min_pct': min((r['gs_pct'] for r in by['vacuum']),
                                               default=float('nan')),
                      'gs_finger_min_pct': gs_min,
                      'placed_wrong_finger': sum(r['placed_wrong'] for r in by['finger']),
                      'gs_met': gs_min >= GS_TARGET_PCT, 'st_met': ratio >= ST_RATIO_TARGET})
    return cells


def table(cells: list[dict[str, Any]]) -> str:
    head = (f"{'robot':6} {'PR':>4} {'n':>2} {'ST cup':>7} {'ST fing':>7} {'ratio':>6} "
            f"{'GS cup':>7} {'GS fing':>7} {'wrong':>5}  targets (GS >= {GS_TARGET_PCT:g} %, "
            f'ratio >= {ST_RATIO_TARGET:g})')
    lines = [head, '-' * len(head)]
    for c in cells:
        verdict = ', '.join(f'{name} {"met" if ok else "MISSED"}'
                            for name, ok in (('GS', c['gs_met']), ('ST', c['st_met'])))
        lines.append(
            f"{c['robot']:6} {c['placement_rate_per_min']:4g} {c['seeds']:2d} "
            f"{c['st_vacuum_per_min']:7.2f} {c['st_finger_per_min']:7.2f} {c['st_ratio']:6.3f} "
            f"{c['gs_vacuum_min_pct']:7.1f} {c['gs_finger_min_pct']:7.1f} "
            f"{c['placed_wrong_finger']:5d}  {verdict}")
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robots', nargs='+', default=['ur5e', 'delta'],
                        choices=('ur5e', 'delta', 'gantry'))
    parser.add_argument('--rates', nargs='+', type=float, default=[10.0, 20.0, 30.0])
    parser.add_argument('--seeds', nargs='+', type=int, default=[1, 2, 3])
    parser.add_argument('--duration-s', type=float, default=600.0)
    parser.add_argument('--rule', default='spt')
    parser.add_argument('--planning-time-scale', type=float, default=0.0,
                        help='sim s per wall s of planning (0: the same stream for both)')
    parser.add_argument('--workers', type=int, default=0, help='0 = os.cpu_count()')
    parser.add_argument('--out', default='', help='output folder (default: a temp folder)')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    out = Path(args.out or tempfile.mkdtemp(prefix='raapwaste-bench-gripper-'))
    stream = sys.stderr if args.json else sys.stdout
    base = SweepConfig(robots=tuple(args.robots), rules=(args.rule.upper(),),
                       placement_rates_per_min=tuple(args.rates), seeds=tuple(args.seeds),
                       duration_s=args.duration_s, mode='headless', workers=args.workers,
                       planning_time_scale=args.planning_time_scale)
    try:
        base.check()
    except ValueError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    rows: dict[str, list[dict[str, Any]]] = {g: [] for g in GRIPPERS}
    walls = {}
    for gripper in GRIPPERS:
        summary = sweep(replace(base, gripper=gripper, output_dir=str(out / gripper)), stream,
                        on_row=rows[gripper].append)
        walls[gripper] = summary['wall_s']
        if summary['failed']:
            print(f'error: {summary["failed"]} {gripper} trials failed; see {out / gripper}',
                  file=sys.stderr)
            return 1
    cells = compare(rows)
    met = all(c['gs_met'] and c['st_met'] for c in cells)
    print(f"\nfinger vs vacuum, {args.rule.upper()}, {args.duration_s:g} s sim per trial, seeds "
          f"{args.seeds}, planning time scale {args.planning_time_scale:g} (wall: "
          f"{walls['vacuum']:.0f} s cup, {walls['finger']:.0f} s fingers)\n{table(cells)}\n"
          f"all targets {'met' if met else 'NOT met'}; trials in {out}", file=stream)
    if args.json:
        print(json.dumps({'cells': cells, 'wall_s': walls, 'all_met': met,
                          'gs_target_pct': GS_TARGET_PCT, 'st_ratio_target': ST_RATIO_TARGET,
                          'duration_s': args.duration_s, 'seeds': args.seeds,
                          'rule': args.rule}, sort_keys=True))
    return 0


if __name__ == '__main__':
    sys.exit(main())
