"""The full node graph's sorting figures: ST, SR, GS and the real-time factor it reached.

Usage: python -m bench.bench_trial [--duration-s 600] [--real-time-factor 2] [--robots ...]
       [--gripper vacuum|finger] [--rules ...] [--rates ...] [--seed 1] [--json]

Grid: UR5e and delta (the vacuum cup, ``--gripper finger`` the two fingers), FIFO and SPT,
PR 10/20/30 per minute, 600 s of sim time each (``--duration-s`` shortens). Each trial is
``raapwaste run`` — every node its own process, DDS between them — on a ROS_DOMAIN_ID of its
own. The reached real-time factor is measured from
``/clock`` against the wall clock (first to last message), so startup does not count.

The paper: ST 12.5/min (UR5e, real cell) and 22.5/min (delta, simulated), 600 s at 0.35 m/s;
the aim is to beat both with SR >= 95 % when PR is below the robot's capacity.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

from raapwaste_launch.trial import GRIPPERS
from raapwaste_runtime.domains import hold_domain
from raapwaste_runtime.paths import REPO

PAPER_ST_PER_MIN = {'ur5e': 12.5, 'delta': 22.5}


def free_domain() -> AbstractContextManager[int]:
    """Hold a ROS_DOMAIN_ID no test or other bench uses (from the top: tests pick 1..100)."""
    return hold_domain(range(101, 0, -1))


class TopicWatch:
    """Listens on ``domain`` to ``topics`` (name -> (message type, callback)) in a thread."""

    def __init__(self, domain: int, topics: dict[str, tuple[Any, Callable[[Any], None]]]
                 ) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import qos_profile_sensor_data

        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=domain)
        self._node = rclpy.create_node('bench_topic_watch', context=self._context)
        for name, (msg_type, callback) in topics.items():
            self._node.create_subscription(msg_type, name, callback, qos_profile_sensor_data)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self._context.ok():
            try:
                self._executor.spin_once(timeout_sec=0.1)
            except Exception:  # noqa: BLE001 - the context went down under the spin
                return

    def close(self) -> None:
        import rclpy

        rclpy.try_shutdown(context=self._context)
        self._thread.join(timeout=2.0)


class ClockWatch:
    """Listens to /clock on ``domain``: first and last (wall, sim) pairs."""

    def __init__(self, domain: int) -> None:
        from rosgraph_msgs.msg import Clock

        self.first: tuple[float, float] | None = None
        self.last: tuple[float, float] | None = None
        self._watch = TopicWatch(domain, {'/clock': (Clock, self._on_clock)})

    def _on_clock(self, msg: Any) -> None:
        sample = (time.monotonic(), msg.clock.sec + 1e-9 * msg.clock.nanosec)
        if self.first is None:
            self.first = sample
        self.last = sample

    def factor(self) -> float:
        if self.first is None or self.last is None or self.last[0] <= self.first[0]:
            return 0.0
        return (self.last[1] - self.first[1]) / (self.last[0] - self.first[0])

    def close(self) -> None:
        self._watch.close()


def run_one(robot: str, rule: str, rate: float, args: argparse.Namespace,
            out: Path) -> dict[str, Any]:
    """One ``raapwaste run``; its figures, or the reason it failed."""
    report_dir = out / f'{robot}-{args.gripper}-{rule}-pr{rate:g}'
    row: dict[str, Any] = {'robot': robot, 'gripper': args.gripper, 'rule': rule,
                           'placement_rate_per_min': rate,
                           'duration_s': args.duration_s,
                           'real_time_factor_asked': args.real_time_factor}
    cmd = [str(REPO / '.venv' / 'bin' / 'raapwaste'), 'run', '--robot', robot,
           '--gripper', args.gripper, '--rule', rule,
           '--placement-rate', str(rate), '--duration-s', str(args.duration_s),
           '--real-time-factor', str(args.real_time_factor), '--seed', str(args.seed),
           '--report-dir', str(report_dir)]
    with free_domain() as domain:
        env = {**os.environ, 'ROS_DOMAIN_ID': str(domain),
               'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
        watch = ClockWatch(domain)
        t0 = time.monotonic()
        with open(out / f'{report_dir.name}.log', 'w') as log:
            done = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=REPO, env=env,
                                  timeout=120.0 + 20.0 * args.duration_s)
        row['wall_s'] = time.monotonic() - t0
        watch.close()
    row['real_time_factor_reached'] = watch.factor()
    report_path = report_dir / 'report.json'
    if done.returncode != 0 or not report_path.exists():
        row['error'] = f'exit {done.returncode}; see {out / report_dir.name}.log'
        return row
    report = json.loads(report_path.read_text())
    metrics, counts = report['metrics'], report['counts']
    row.update(st_per_min=metrics['sorting_throughput_per_min'],
               sr_pct=metrics['sorting_ratio_pct'], gs_pct=metrics['grasping_success_pct'],
               detected=counts['detected'], placed_correct=counts['placed_correct'],
               placed_wrong=counts['placed_wrong'], missed=counts['missed'],
               dropped=counts['dropped'], left_belt=counts['left_belt'],
               report=str(report_path))
    return row


def table(rows: list[dict[str, Any]]) -> str:
    head = (f"{'robot':6} {'grip':6} {'rule':4} {'PR':>4} {'ST/min':>7} {'SR %':>6} {'GS %':>6} "
            f"{'placed':>6} {'wrong':>5} {'det':>4} {'RTF':>9} {'wall s':>7}")
    lines = [head, '-' * len(head)]
    for r in rows:
        if 'error' in r:
            lines.append(f"{r['robot']:6} {r['gripper']:6} {r['rule']:4} "
                         f"{r['placement_rate_per_min']:4g} FAILED: {r['error']}")
            continue
        rtf = f"{r['real_time_factor_reached']:.2f}/{r['real_time_factor_asked']:g}"
        lines.append(
            f"{r['robot']:6} {r['gripper']:6} {r['rule']:4} {r['placement_rate_per_min']:4g} "
            f"{r['st_per_min']:7.2f} {r['sr_pct']:6.1f} {r['gs_pct']:6.1f} "
            f"{r['placed_correct']:6d} {r['placed_wrong']:5d} {r['detected']:4d} {rtf:>9} "
            f"{r['wall_s']:7.0f}")
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration-s', type=float, default=600.0,
                        help='sim seconds per trial (the paper: 600)')
    parser.add_argument('--real-time-factor', type=float, default=2.0,
                        help='asked of the sim; the graph is reliable up to ~2 on a loaded '
                             '2-core machine (its DDS round trips are wall time)')
    parser.add_argument('--robots', nargs='+', default=['ur5e', 'delta'])
    parser.add_argument('--gripper', default='vacuum', choices=GRIPPERS)
    parser.add_argument('--rules', nargs='+', default=['fifo', 'spt'])
    parser.add_argument('--rates', nargs='+', type=float, default=[10.0, 20.0, 30.0])
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--out', default='', help='reports and logs (default: a temp folder)')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    if args.duration_s <= 0 or args.real_time_factor <= 0:
        print('error: --duration-s and --real-time-factor must be > 0 (the closed loop needs '
              'a finite factor)', file=sys.stderr)
        return 2
    out = Path(args.out or tempfile.mkdtemp(prefix='raapwaste-bench-trial-'))
    out.mkdir(parents=True, exist_ok=True)
    stream = sys.stderr if args.json else sys.stdout
    rows = []
    for robot in args.robots:
        for rule in args.rules:
            for rate in args.rates:
                row = run_one(robot, rule, rate, args, out)
                rows.append(row)
                print(table([row]).splitlines()[-1], file=stream, flush=True)
    print('\n' + table(rows), file=stream)
    print(f'paper: ST {PAPER_ST_PER_MIN["ur5e"]}/min UR5e, {PAPER_ST_PER_MIN["delta"]}/min '
          f'delta (600 s); reports in {out}', file=stream)
    if args.json:
        print(json.dumps({'trials': rows, 'paper_st_per_min': PAPER_ST_PER_MIN,
                          'duration_s': args.duration_s, 'gripper': args.gripper,
                          'real_time_factor_asked': args.real_time_factor}, sort_keys=True))
    return 1 if any('error' in r for r in rows) else 0


if __name__ == '__main__':
    sys.exit(main())
