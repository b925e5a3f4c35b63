"""Decision latency of the scheduler: median and p95 per robot, rule, queue size n and
projection count k, with the share of time per stage; and serial vs threads vs processes for
evaluating a batch of candidates.

Usage: python bench/bench_scheduler.py [--robots ur5e delta gantry] [--rules fifo spt]
       [--n 5 20 50] [--k 10 20] [--repeats 15] [--json]
Each repeat is a fresh random scene (seeded) with a cold stage-1 cache (the per-bin place
motions, computed once per scheduler, stay warm). Target: SPT, n = 20, k = 20, median < 10 ms.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from typing import Any

import numpy as np

from raapwaste_robots.collision import CollisionWorld
from raapwaste_robots.loader import load_cell, load_robot
from raapwaste_robots.model import RobotModel
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.pipeline import PerThreadChecker, PickPlacePipeline, StartState
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import GraspCandidate, GripperKind, ProjectedGrasp
from raapwaste_scheduler.scheduler import Scheduler, downstream_limit_x_m

MATERIALS = ('stone', 'wood', 'plastic')


def scene(robot: RobotModel, n: int, rng: np.random.Generator) -> list[GraspCandidate]:
    """n objects spread from 1.5 m upstream of the robot to its downstream reach."""
    x_hi = downstream_limit_x_m(robot)
    xs = rng.uniform(x_hi - 2.0, x_hi, n)
    return [GraspCandidate(i, MATERIALS[i % 3], GripperKind.VACUUM, float(x),
                           float(rng.uniform(-0.2, 0.2)), 0.04, float(rng.uniform(-1, 1)), 0.0)
            for i, x in enumerate(sorted(xs))]


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q))


def bench_decisions(robot_name: str, rule: str, n: int, k: int, repeats: int) -> dict[str, Any]:
    robot = load_robot(robot_name, 'vacuum')
    world = CollisionWorld(load_cell(), robot)
    sched = Scheduler(robot, world, SchedulerConfig(rule=rule, projection_count=k))
    rng = np.random.default_rng(1)
    latencies: list[float] = []
    stages: Counter[str] = Counter()
    planned = evaluated = 0
    for _ in range(repeats):
        sched.queue.clear()
        sched.pipeline.clear_cache()
        for cand in scene(robot, n, rng):
            sched.push(cand)
        plan = sched.decide(robot.home, 0.0)
        stats = sched.last_stats
        assert stats is not None
        latencies.append(stats.latency_s * 1e3)
        stages.update(stats.stage_time_s)
        planned += int(hasattr(plan, 'segments'))
        evaluated += stats.candidates_evaluated
    total = sum(stages.values()) or 1.0
    return {'robot': robot_name, 'rule': rule, 'n': n, 'k': k, 'repeats': repeats,
            'median_ms': statistics.median(latencies), 'p95_ms': percentile(latencies, 95),
            'plans': planned, 'pipelines_per_decision': evaluated / repeats,
            'stage_share': {s: round(t / total, 3) for s, t in sorted(stages.items())}}


# -- parallel evaluation: the same batch of candidates, three ways -----------------------------

_WORKER: dict[str, Any] = {}


def _init_worker(robot_name: str) -> None:
    robot = load_robot(robot_name, 'vacuum')
    _WORKER['pipe'] = PickPlacePipeline(robot, CollisionWorld(load_cell(), robot),
                                        SchedulerConfig())
    _WORKER['start'] = StartState(robot.home, 0.0)


def _plan_in_worker(pg: ProjectedGrasp) -> object:
    return _WORKER['pipe'].plan(pg, _WORKER['start'])


def bench_parallel(robot_name: str, count: int, workers: int = 2) -> dict[str, Any]:
    robot = load_robot(robot_name, 'vacuum')
    cfg = SchedulerConfig()
    rng = np.random.default_rng(2)
    times = projection_times(cfg.min_lead_s, 20, cfg.projection_step_s)
    pgs = [pg for cand in scene(robot, 20, rng) for pg in project(cand, times, 0.35)][:count]
    start = StartState(robot.home, 0.0)
    out: dict[str, Any] = {'robot': robot_name, 'candidates': len(pgs), 'workers': workers}
    serial = PickPlacePipeline(robot, CollisionWorld(load_cell(), robot), cfg)
    t0 = time.perf_counter()
    for pg in pgs:
        serial.plan(pg, start)
    out['serial_ms'] = (time.perf_counter() - t0) * 1e3
    threaded = PickPlacePipeline(robot, PerThreadChecker(
        lambda: CollisionWorld(load_cell(), robot)), cfg)
    with ThreadPoolExecutor(workers) as pool:
        list(pool.map(lambda pg: threaded.plan(pg, start), pgs[:workers]))  # warm the worlds
        threaded.clear_cache()
        t0 = time.perf_counter()
        list(pool.map(lambda pg: threaded.plan(pg, start), pgs))
        out['threads_ms'] = (time.perf_counter() - t0) * 1e3
    with ProcessPoolExecutor(workers, initializer=_init_worker, initargs=(robot_name,)) as pool:
        list(pool.map(_plan_in_worker, pgs[:workers]))  # start the workers
        t0 = time.perf_counter()
        list(pool.map(_plan_in_worker, pgs, chunksize=max(1, len(pgs) // (4 * workers))))
        out['processes_ms'] = (time.perf_counter() - t0) * 1e3
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robots', nargs='+', default=['ur5e', 'delta', 'gantry'])
    parser.add_argument('--rules', nargs='+', default=['fifo', 'spt'])
    parser.add_argument('--n', nargs='+', type=int, default=[5, 20, 50])
    parser.add_argument('--k', nargs='+', type=int, default=[10, 20])
    parser.add_argument('--repeats', type=int, default=15)
    parser.add_argument('--parallel-candidates', type=int, default=120,
                        help='batch size of the serial/threads/processes comparison (0: skip)')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    rows = [bench_decisions(robot, rule, n, k, args.repeats)
            for robot in args.robots for rule in args.rules for n in args.n for k in args.k]
    parallel = [bench_parallel(robot, args.parallel_candidates) for robot in args.robots] \
        if args.parallel_candidates > 0 else []
    if args.json:
        json.dump({'decisions': rows, 'parallel': parallel}, sys.stdout)
        print()
        return 0
    print(f'{"robot":7} {"rule":5} {"n":>3} {"k":>3} {"median ms":>10} {"p95 ms":>8} '
          f'{"plans":>6} {"pipelines":>9}  stage share')
    for r in rows:
        share = ' '.join(f'{s}={v:.0%}' for s, v in r['stage_share'].items())
        print(f'{r["robot"]:7} {r["rule"]:5} {r["n"]:3d} {r["k"]:3d} {r["median_ms"]:10.2f} '
              f'{r["p95_ms"]:8.2f} {r["plans"]:3d}/{r["repeats"]:<2d} '
              f'{r["pipelines_per_decision"]:9.1f}  {share}')
    for p in parallel:
        print(f'parallel {p["robot"]}: {p["candidates"]} candidates, {p["workers"]} workers: '
              f'serial {p["serial_ms"]:.1f} ms, threads {p["threads_ms"]:.1f} ms, '
              f'processes {p["processes_ms"]:.1f} ms')
    return 0


if __name__ == '__main__':
    sys.exit(main())
