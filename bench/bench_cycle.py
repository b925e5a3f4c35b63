"""Benchmark of what a robot can pick from the belt and how long one sorting cycle takes.

For each robot, with the trial's scheduler parameters (``config/scheduler.yaml`` and
``config/scheduler/<robot>.yaml``):

- the pick map: a grasp at every point of a grid over the belt, planned from home with time to
  spare, feasible or not (and the stage that refused it); the longest feasible run along the
  belt per lateral position is the time a piece stays pickable (its *window*);
- the cycle: from above each bin, a piece detected upstream at several lateral positions, the
  first feasible plan (the earliest pick): its motion time and the share of each segment.

A robot sorts a stream of pieces without losses only while its cycle is shorter than the
window, so both figures decide SR and ST before any trial runs.

Each robot runs in two set-ups side by side, so that a gain is a ratio measured in one run:
its own cell with the default motion profile (the trial's default) and the shared cell with
the conservative profile (the figures before the per-robot cells). The cycle also gives the
largest base rotation of a transfer (the first joint's travel between the pick and the place
configuration; meaningful for an arm whose first joint turns about the vertical).

Prints a table and the map; with ``--json`` one JSON object on stdout.

Usage: python -m bench.bench_cycle [--robots ur5e delta gantry] [--setups own/default
shared/conservative] [--json] [--map]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from raapwaste_robots import available_robots, load_cell, load_robot
from raapwaste_robots.collision import CollisionWorld
from raapwaste_robots.loader import available_cells
from raapwaste_scheduler.config import load_scheduler_config
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.pipeline import PickPlacePipeline
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import GraspCandidate, GripperKind, ManipulationPlan

X_M = np.round(np.arange(-1.0, 1.0001, 0.05), 3)
Y_M = (-0.25, -0.2, -0.1, 0.0, 0.1, 0.2, 0.25)
GRASP_Z_M = 0.03
MARK = {'WORKSPACE': 'w', 'APPROACH': 'A', 'TRACKING': 'T', 'RETREAT': 'R',
        'SYNCHRONISATION': 's', 'PRE_PLACE': 'P', 'PLACE_POSE': 'B', 'PLACE_APPROACH': 'B'}


def _grasp(object_id: int, x_m: float, y_m: float, kind: GripperKind) -> GraspCandidate:
    return GraspCandidate(object_id, 'stone', kind, x_m, y_m, GRASP_Z_M, 0.0, 0.0)


def pick_map(pipeline: PickPlacePipeline, kind: GripperKind) -> dict[str, Any]:
    """Feasibility of a grasp at each grid point, from home at rest 10 s before."""
    robot, speed = pipeline.robot, pipeline.config.belt_speed_mps
    start = StartState(np.asarray(robot.home, dtype=float), -10.0)
    rows, windows, refusals = [], {}, Counter()
    step_s = float(X_M[1] - X_M[0]) / speed
    for j, y in enumerate(Y_M):
        row, run, best = '', 0, 0
        for i, x in enumerate(X_M):
            pg = project(_grasp(1000 * j + i, float(x), y, kind), [0.0], speed)[0]
            result = pipeline.plan(pg, start)
            ok = isinstance(result, ManipulationPlan)
            if not ok:
                refusals[result.stage.name] += 1
            row += '.' if ok else MARK.get(result.stage.name, '?')
            run = run + 1 if ok else 0
            best = max(best, run)
        rows.append(row)
        windows[f'{y:+.2f}'] = best * step_s
    feasible = sum(r.count('.') for r in rows) / sum(len(r) for r in rows)
    return {'rows': rows, 'window_s_by_y': windows, 'feasible_share': feasible,
            'refusals': dict(refusals)}


def cycle(pipeline: PickPlacePipeline, kind: GripperKind) -> dict[str, Any]:
    """The earliest feasible plan from above each bin for pieces detected 1.2 m upstream."""
    robot, c = pipeline.robot, pipeline.config
    motions, waits, shares = [], [], Counter()
    rotations: list[float] = []
    unplannable = 0
    serial = 0
    for q_bin in robot.place_configurations.values():
        start = StartState(np.asarray(q_bin, dtype=float), 0.0)
        for y in (-0.2, -0.1, 0.0, 0.1, 0.2):
            serial += 1
            times = projection_times(c.min_lead_s, 40, c.projection_step_s)
            plan = next((r for pg in project(_grasp(serial, -1.2, y, kind), times,
                                             c.belt_speed_mps)
                         if isinstance(r := pipeline.plan(pg, start), ManipulationPlan)), None)
            if plan is None:
                unplannable += 1
                continue
            motion = sum(s.trajectory.duration_s for s in plan.segments)
            motions.append(motion)
            # the first joint's farthest excursion from the grasp: the transfer from the bin
            # the robot starts above (the approach) and the one to the next bin (pre-place)
            pick = plan.segments[0].trajectory.points[-1].positions[0]
            rotations.append(max(abs(p.positions[0] - pick) for s in plan.segments
                                 for p in s.trajectory.points))
            waits.append(plan.duration_s - motion)
            for segment in plan.segments:
                shares[segment.name] += segment.trajectory.duration_s
    total = sum(shares.values()) or 1.0
    return {'cycle_s_mean': float(np.mean(motions)) if motions else float('nan'),
            'cycle_s_min': float(np.min(motions)) if motions else float('nan'),
            'cycle_s_max': float(np.max(motions)) if motions else float('nan'),
            'capacity_per_min': 60.0 / float(np.mean(motions)) if motions else 0.0,
            'segment_share': {k: v / total for k, v in sorted(shares.items())},
            'transfer_rotation_rad_max': max(rotations, default=float('nan')),
            'unplannable': unplannable}


def bench_robot(name: str, gripper: str, cell: str = 'shared',
                motion_profile: str = 'default') -> dict[str, Any]:
    """Pick map and cycle of one robot in ``cell`` with ``motion_profile``."""
    robot = load_robot(name, gripper, cell=cell, motion_profile=motion_profile)
    cell_description = load_cell(name=cell)
    pipeline = PickPlacePipeline(robot, CollisionWorld(cell_description, robot),
                                 load_scheduler_config(name, motion_profile=motion_profile),
                                 cell_description)
    kind = robot.gripper.kind
    return {'map': pick_map(pipeline, kind), 'cycle': cycle(pipeline, kind)}


def _table(results: dict[str, dict[str, Any]], show_map: bool) -> str:
    lines = [f'{"robot cell/profile":30} {"cycle s (min-max)":>20} {"capacity/min":>13} '
             f'{"window s at y=-0.2/0/+0.2":>27} {"pickable":>9} {"max base turn":>14}']
    for name, r in results.items():
        cyc, win = r['cycle'], r['map']['window_s_by_y']
        lines.append(f'{name:30} {cyc["cycle_s_mean"]:7.2f} ({cyc["cycle_s_min"]:.2f}-'
                     f'{cyc["cycle_s_max"]:.2f}) {cyc["capacity_per_min"]:13.1f} '
                     f'{win["-0.20"]:9.2f} {win["+0.00"]:8.2f} {win["+0.20"]:8.2f} '
                     f'{r["map"]["feasible_share"]:9.0%} '
                     f'{np.degrees(cyc["transfer_rotation_rad_max"]):11.0f} deg')
    lines.append('segment shares of the cycle:')
    for name, r in results.items():
        parts = ', '.join(f'{k} {v:.0%}' for k, v in r['cycle']['segment_share'].items())
        lines.append(f'  {name:30} {parts}')
    if show_map:
        for name, r in results.items():
            lines.append(f'pick map of {name}: x {X_M[0]:+.2f} .. {X_M[-1]:+.2f} m (step '
                         f'{X_M[1] - X_M[0]:.2f}); . feasible, w workspace, T tracking, '
                         'R retreat, A approach, P pre-place')
            for y, row in zip(Y_M, r['map']['rows']):
                lines.append(f'  y {y:+.2f} {row}')
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robots', nargs='+', default=available_robots(),
                        choices=available_robots())
    parser.add_argument('--gripper', default='vacuum', choices=('vacuum', 'finger'))
    parser.add_argument('--setups', nargs='+', default=('own/default', 'shared/conservative'),
                        help="cell/motion-profile pairs; cell 'own' is the robot's own cell "
                             f'(cells: {", ".join(available_cells())})')
    parser.add_argument('--map', action='store_true', help='print the pick maps too')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    results = {}
    for name in args.robots:
        for setup in args.setups:
            cell, _, profile = setup.partition('/')
            cell = name if cell == 'own' else cell
            results[f'{name} {cell}/{profile or "default"}'] = bench_robot(
                name, args.gripper, cell, profile or 'default')
    if args.json:
        print(json.dumps({'gripper': args.gripper, 'robots': results}, sort_keys=True))
    else:
        print(_table(results, args.map))
    return 0


if __name__ == '__main__':
    sys.exit(main())
