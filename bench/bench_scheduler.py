"""Decision latency of the scheduler: median and p95 per robot, rule, queue size n and
projection count k, with the share of time per stage; and serial vs threads vs processes for
evaluating a batch of candidates.

Usage: python bench/bench_scheduler.py [--robots ur5e delta gantry]
       [--rules fifo spt slack lookahead] [--n 5 20 50] [--k 10 20] [--repeats 15]
       [--gripper vacuum|finger] [--json]
Each repeat is a fresh random scene (seeded) with a cold stage-1 cache (the per-bin place
motions, computed once per scheduler, stay warm), with the trial's parameters of each robot
(``config/scheduler.yaml`` and ``config/scheduler/<robot>.yaml``). Targets at n = 20, k = 20:
SPT's median < 10 ms, slack's and lookahead's <= 20 ms (the planning budget); the table says
per robot whether each is met, and the machine's load (the machine is shared: a figure without
its load says little). Beside the wall time, the decision's CPU time (the thread's: serial
evaluation runs in it), which a loaded machine inflates far less.
"""

from __future__ import annotations

import argparse
import json
import os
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
from raapwaste_scheduler.config import load_scheduler_config
from raapwaste_scheduler.motions import PerThreadChecker, StartState
from raapwaste_scheduler.pipeline import PickPlacePipeline
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import GraspCandidate, GripperKind, ProjectedGrasp
from raapwaste_scheduler.scheduler import Scheduler, downstream_limit_x_m

MATERIALS = ('stone', 'wood', 'plastic')
TARGET = {'n': 20, 'k': 20}
TARGET_MEDIAN_MS = {'spt': 10.0, 'slack': 20.0, 'lookahead': 20.0}
"""The targets: median decision latency at n = 20, k = 20, per rule."""


def scene(robot: RobotModel, n: int, rng: np.random.Generator) -> list[GraspCandidate]:
    """n objects spread from 1.5 m upstream of the robot to its downstream reach, grasped as
    the robot's gripper grasps them (the cup 40 mm up; the fingertips at the finger model's
    height for a 40 mm piece, pre-shaped to a 25-80 mm width plus the margin)."""
    x_hi = downstream_limit_x_m(robot)
    xs = rng.uniform(x_hi - 2.0, x_hi, n)
    grip = robot.gripper
    kind = grip.kind
    out = []
    for i, x in enumerate(sorted(xs)):
        y, yaw, width = (float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-1, 1)),
                         float(rng.uniform(0.025, 0.08)))
        if kind is GripperKind.FINGER:
            out.append(GraspCandidate(i, MATERIALS[i % 3], kind, float(x), y,
                                      grip.finger_tip_height_m(0.04), yaw, 0.0,
                                      grip.preshape_opening_m(width)))
        else:
            out.append(GraspCandidate(i, MATERIALS[i % 3], kind, float(x), y, 0.04, yaw, 0.0))
    return out


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q))


def bench_decisions(robot_name: str, rule: str, n: int, k: int, repeats: int,
                    gripper: str = 'vacuum') -> dict[str, Any]:
    robot = load_robot(robot_name, gripper)
    cell = load_cell()
    world = CollisionWorld(cell, robot)
    sched = Scheduler(robot, world,
                      load_scheduler_config(robot.name, rule=rule, projection_count=k),
                      cell=cell)
    rng = np.random.default_rng(1)
    latencies: list[float] = []
    cpu_ms: list[float] = []
    stages: Counter[str] = Counter()
    planned = evaluated = verified = 0
    for _ in range(repeats):
        sched.queue.clear()
        sched.pipeline.clear_cache()
        for cand in scene(robot, n, rng):
            sched.push(cand)
        cpu0 = time.thread_time()
        plan = sched.decide(robot.home, 0.0)
        cpu_ms.append((time.thread_time() - cpu0) * 1e3)
        stats = sched.last_stats
        assert stats is not None
        latencies.append(stats.latency_s * 1e3)
        stages.update(stats.stage_time_s)
        planned += int(hasattr(plan, 'segments'))
        evaluated += stats.candidates_evaluated
        verified += stats.plans_verified
    total = sum(stages.values()) or 1.0
    median = statistics.median(latencies)
    target = TARGET_MEDIAN_MS.get(rule) if (n, k) == (TARGET['n'], TARGET['k']) else None
    return {'robot': robot_name, 'gripper': gripper, 'rule': rule, 'n': n, 'k': k,
            'repeats': repeats,
            'median_ms': median, 'p95_ms': percentile(latencies, 95),
            'median_cpu_ms': statistics.median(cpu_ms), 'target_ms': target,
            'plans': planned, 'pipelines_per_decision': evaluated / repeats,
            'verified_per_decision': verified / repeats,
            'stage_share': {s: round(t / total, 3) for s, t in sorted(stages.items())},
            'target_met': median <= target if target is not None else None}


def load_average() -> list[float]:
    """The machine's 1, 5 and 15 minute load averages (empty where the OS has none)."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return []


def target_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Per robot and rule of the run with a target, whether it is met (or that the run did
    not measure any)."""
    lines = []
    for robot in dict.fromkeys(r['robot'] for r in rows):
        hit = [r for r in rows if r['robot'] == robot and r['target_met'] is not None]
        if not hit:
            lines.append(f'target {robot}: not measured (needs --rules spt, slack or '
                         'lookahead with --n 20 --k 20)')
        for r in hit:
            verdict = 'met' if r['target_met'] else 'NOT met'
            lines.append(f'target {robot} {r["rule"]}: {verdict} (median {r["median_ms"]:.2f} '
                         f'ms wall, {r["median_cpu_ms"]:.2f} ms CPU; target {r["target_ms"]:g} '
                         'ms)')
    return lines


# -- parallel evaluation: the same batch of candidates, three ways -----------------------------

_WORKER: dict[str, Any] = {}


def _init_worker(robot_name: str, gripper: str) -> None:
    robot = load_robot(robot_name, gripper)
    _WORKER['pipe'] = PickPlacePipeline(robot, CollisionWorld(load_cell(), robot),
                                        load_scheduler_config(robot_name))
    _WORKER['start'] = StartState(robot.home, 0.0)


def _plan_in_worker(pg: ProjectedGrasp) -> object:
    return _WORKER['pipe'].plan(pg, _WORKER['start'])


def bench_parallel(robot_name: str, count: int, workers: int = 2,
                   gripper: str = 'vacuum') -> dict[str, Any]:
    robot = load_robot(robot_name, gripper)
    cfg = load_scheduler_config(robot_name)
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
    with ProcessPoolExecutor(workers, initializer=_init_worker,
                             initargs=(robot_name, gripper)) as pool:
        list(pool.map(_plan_in_worker, pgs[:workers]))  # start the workers
        t0 = time.perf_counter()
        list(pool.map(_plan_in_worker, pgs, chunksize=max(1, len(pgs) // (4 * workers))))
        out['processes_ms'] = (time.perf_counter() - t0) * 1e3
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--robots', nargs='+', default=['ur5e', 'delta', 'gantry'])
    parser.add_argument('--rules', nargs='+', default=['fifo', 'spt', 'slack', 'lookahead'])
    parser.add_argument('--n', nargs='+', type=int, default=[5, 20, 50])
    parser.add_argument('--k', nargs='+', type=int, default=[10, 20])
    parser.add_argument('--repeats', type=int, default=15)
    parser.add_argument('--gripper', default='vacuum', choices=('vacuum', 'finger'))
    parser.add_argument('--parallel-candidates', type=int, default=120,
                        help='batch size of the serial/threads/processes comparison (0: skip)')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    load_before = load_average()
    rows = [bench_decisions(robot, rule, n, k, args.repeats, args.gripper)
            for robot in args.robots for rule in args.rules for n in args.n for k in args.k]
    load_after = load_average()
    parallel = [bench_parallel(robot, args.parallel_candidates, gripper=args.gripper)
                for robot in args.robots] \
        if args.parallel_candidates > 0 else []
    if args.json:
        json.dump({'decisions': rows, 'parallel': parallel, 'gripper': args.gripper,
                   'target_median_ms': TARGET_MEDIAN_MS,
                   'load_before': load_before, 'load_after': load_after}, sys.stdout)
        print()
        return 0
    print(f'gripper {args.gripper}; load average (1, 5, 15 min): {load_before} before, '
          f'{load_after} after ({os.cpu_count()} cores)')
    print(f'{"robot":7} {"rule":9} {"n":>3} {"k":>3} {"median ms":>10} {"p95 ms":>8} '
          f'{"CPU ms":>7} {"plans":>6} {"pipelines":>9} {"verified":>8}  stage share')
    for r in rows:
        share = ' '.join(f'{s}={v:.0%}' for s, v in r['stage_share'].items())
        print(f'{r["robot"]:7} {r["rule"]:9} {r["n"]:3d} {r["k"]:3d} {r["median_ms"]:10.2f} '
              f'{r["p95_ms"]:8.2f} {r["median_cpu_ms"]:7.2f} {r["plans"]:3d}/{r["repeats"]:<2d} '
              f'{r["pipelines_per_decision"]:9.1f} {r["verified_per_decision"]:8.1f}  {share}')
    for line in target_lines(rows):
        print(line)
    for p in parallel:
        print(f'parallel {p["robot"]}: {p["candidates"]} candidates, {p["workers"]} workers: '
              f'serial {p["serial_ms"]:.1f} ms, threads {p["threads_ms"]:.1f} ms, '
              f'processes {p["processes_ms"]:.1f} ms')
    return 0


if __name__ == '__main__':
    sys.exit(main())
