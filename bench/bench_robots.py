"""Benchmark of the robot models: FK, IK, nearest IK and collision queries per robot.

Prints a table (microseconds per call and calls per second); with ``--json`` exactly one JSON
object on stdout. Targets on the reference machine: IK under 50 us a call, a full-robot
collision query against the cell under 100 us.

Usage: python bench/bench_robots.py [--json] [--calls N] [--robots ur5e delta gantry]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np

from raapwaste_robots import RobotError, RobotModel, available_robots, load_cell, load_robot
from raapwaste_robots.collision import CollisionWorld

IK_TARGET_US = 50.0
COLLISION_TARGET_US = 100.0


def _per_call_us(func: Callable[[object], object], inputs: Sequence[object],
                 repeats: int = 5) -> float:
    """Median over ``repeats`` runs of the mean time per call (us) over ``inputs``."""
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        for item in inputs:
            func(item)
        runs.append((time.perf_counter() - start) / len(inputs) * 1e6)
    return statistics.median(runs)


def _samples(robot: RobotModel, count: int, rng: np.random.Generator
             ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Joint states and their tool poses that IK can reach."""
    qs, poses = [], []
    while len(qs) < count:
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        try:
            pose = robot.fk(q)
        except RobotError:
            continue
        if robot.ik(pose).reachable:
            qs.append(q)
            poses.append(pose)
    return qs, poses


def bench_robot(name: str, calls: int, seed: int) -> dict[str, float]:
    """Timings of one robot (us per call)."""
    robot = load_robot(name)
    world = CollisionWorld(load_cell(), robot)
    rng = np.random.default_rng(seed)
    qs, poses = _samples(robot, calls, rng)
    # Collision queries at states near the belt and bins, as the planner asks them.
    near = [robot.home + rng.normal(0.0, 0.05, len(robot.joint_names)) for _ in range(calls)]
    near = [np.clip(q, robot.limits.lower, robot.limits.upper) for q in near]
    pairs = list(zip(poses, qs))
    out = {
        'fk_us': _per_call_us(robot.fk, qs),
        'ik_us': _per_call_us(robot.ik, poses),
        'nearest_ik_us': _per_call_us(lambda p: robot.nearest_ik(p[0], p[1]), pairs),
        'workspace_us': _per_call_us(robot.workspace, poses),
        'is_free_us': _per_call_us(world.is_free, near),
        'min_clearance_us': _per_call_us(world.min_clearance, near),
    }
    out['ik_solutions_mean'] = float(np.mean([len(robot.ik(p).solutions) for p in poses]))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; returns the exit code (1 when a target is missed)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    parser.add_argument('--calls', type=int, default=2000, help='calls per measurement')
    parser.add_argument('--robots', nargs='*', default=None, help='default: every robot')
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args(argv)
    robots = args.robots or list(available_robots())
    results = {name: bench_robot(name, args.calls, args.seed) for name in robots}
    met = all(r['ik_us'] < IK_TARGET_US and r['is_free_us'] < COLLISION_TARGET_US
              for r in results.values())
    if args.json:
        print(json.dumps({'robots': results, 'targets_us': {'ik': IK_TARGET_US,
                          'collision': COLLISION_TARGET_US}, 'targets_met': met}))
        return 0 if met else 1
    header = (f"{'robot':8} {'FK us':>7} {'FK/s':>8} {'IK us':>7} {'IK/s':>8} {'sols':>5} "
              f"{'near us':>8} {'ws us':>6} {'free us':>8} {'free/s':>8} {'clear us':>9}")
    print(header)
    print('-' * len(header))
    for name, r in results.items():
        print(f"{name:8} {r['fk_us']:7.1f} {1e6 / r['fk_us']:8.0f} {r['ik_us']:7.1f} "
              f"{1e6 / r['ik_us']:8.0f} {r['ik_solutions_mean']:5.1f} {r['nearest_ik_us']:8.1f} "
              f"{r['workspace_us']:6.1f} {r['is_free_us']:8.1f} {1e6 / r['is_free_us']:8.0f} "
              f"{r['min_clearance_us']:9.1f}")
    print(f'targets: IK < {IK_TARGET_US:.0f} us, collision (is_free) < '
          f'{COLLISION_TARGET_US:.0f} us: {"met" if met else "MISSED"}')
    return 0 if met else 1


if __name__ == '__main__':
    sys.exit(main())
