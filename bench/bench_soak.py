"""Soak: a long graph trial at real time, each node's memory sampled every minute.

    .venv/bin/python -m bench.bench_soak                      # delta, PR 60, 60 min of wall time
    .venv/bin/python -m bench.bench_soak --duration-min 20 --json

The trial runs for the wall minutes asked, then gets Ctrl-C. Target: no node's resident memory
grows past its plateau (its figure at ``--plateau-min``) by more than ``--growth-limit-pct``,
and the invariant holds in every live metrics message: every spawned piece in exactly one
terminal bucket. Long: ``./raapwaste bench`` runs it only when named.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.bench_trial import TopicWatch, free_domain
from raapwaste_runtime.paths import REPO
from raapwaste_sim.conversions import BUCKET_FIELDS as BUCKETS

INTERRUPTED = 130
"""``raapwaste run``'s exit code after the Ctrl-C that ends the soak."""


class InvariantWatch:
    """Checks every live metrics message on ``domain``: spawned = the sum of the buckets."""

    def __init__(self, domain: int) -> None:
        from raapwaste_msgs.msg import SortingMetrics

        self.messages = 0
        self.broken: list[str] = []
        self.last: Any = None
        self._watch = TopicWatch(domain, {'/raapwaste/metrics': (SortingMetrics, self._on)})

    def _on(self, msg: Any) -> None:
        self.messages += 1
        self.last = msg
        for counts in (msg.total, *msg.per_material):
            held = sum(getattr(counts, b) for b in BUCKETS)
            if counts.spawned != held and len(self.broken) < 20:
                self.broken.append(f'{msg.elapsed_s:.1f} s, {counts.material}: spawned '
                                   f'{counts.spawned}, in buckets {held}')

    def close(self) -> None:
        self._watch.close()


def children(pid: int) -> dict[int, str]:
    """The processes ``pid`` started: pid → the node's executable name (from /proc)."""
    found = {}
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
            if int(fields[1]) != pid:
                continue
            cmdline = (stat.parent / 'cmdline').read_bytes().split(b'\0')
        except (OSError, IndexError, ValueError):
            continue  # it ended meanwhile
        names = [Path(part.decode()).name for part in cmdline[:2] if part]
        found[int(stat.parent.name)] = next(
            (n for n in names if n.startswith('raapwaste-')), names[-1] if names else '?')
    return found


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def soak(duration_min: float, robot: str, rate: float, sample_s: float
         ) -> tuple[dict[str, list[tuple[float, float]]], InvariantWatch, int]:
    """Run the trial for ``duration_min`` of wall time, then Ctrl-C it; RSS samples
    (minute, MB) per node, what the live metrics said, the exit code."""
    out = Path(tempfile.mkdtemp(prefix='raapwaste-soak-'))
    # Sim time never runs ahead of wall time at factor 1, so the trial outlasts the soak.
    cmd = [str(REPO / '.venv' / 'bin' / 'raapwaste'), 'run', '--robot', robot,
           '--placement-rate', str(rate), '--duration-s', str(duration_min * 60.0 + 600.0),
           '--real-time-factor', '1', '--report-dir', str(out)]
    samples: dict[str, list[tuple[float, float]]] = {}
    with free_domain() as domain, open(out / 'trial.log', 'w') as log:
        env = {**os.environ, 'ROS_DOMAIN_ID': str(domain),
               'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
        watch = InvariantWatch(domain)
        proc = subprocess.Popen(cmd, cwd=REPO, stdout=log, stderr=subprocess.STDOUT, env=env)
        t0 = time.monotonic()
        next_s = 0.0
        while proc.poll() is None:
            now = time.monotonic() - t0
            if now >= duration_min * 60.0:
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=60.0)
                break
            if now >= next_s:
                for pid, name in children(proc.pid).items():
                    mb = rss_mb(pid)
                    if mb is not None:
                        samples.setdefault(name, []).append((now / 60.0, mb))
                next_s += sample_s
            time.sleep(1.0)
        watch.close()
    return samples, watch, int(proc.returncode)


def at(series: list[tuple[float, float]], minute: float) -> float:
    """The sample nearest ``minute``."""
    return min(series, key=lambda s: abs(s[0] - minute))[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration-min', type=float, default=60.0, help='wall minutes')
    parser.add_argument('--robot', default='delta')
    parser.add_argument('--placement-rate', type=float, default=60.0)
    parser.add_argument('--sample-period-s', type=float, default=60.0)
    parser.add_argument('--plateau-min', type=float, default=15.0)
    parser.add_argument('--growth-limit-pct', type=float, default=5.0,
                        help='allowed growth past the plateau (allocator noise)')
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args(argv)
    samples, watch, code = soak(args.duration_min, args.robot, args.placement_rate,
                                 args.sample_period_s)
    plateau_min = min(args.plateau_min, args.duration_min / 2.0)
    nodes = {}
    for name, series in sorted(samples.items()):
        plateau = at(series, plateau_min)
        later = [mb for minute, mb in series if minute >= plateau_min] or [plateau]
        growth = 100.0 * (max(later) - plateau) / plateau
        nodes[name] = {'first_mb': round(series[0][1], 1), 'plateau_mb': round(plateau, 1),
                       'max_after_plateau_mb': round(max(later), 1),
                       'final_mb': round(series[-1][1], 1), 'growth_pct': round(growth, 2),
                       'ok': growth <= args.growth_limit_pct}
    last = watch.last
    invariant = watch.messages > 0 and not watch.broken
    metrics = None if last is None else {
        'sim_s': round(last.elapsed_s, 1), 'st_per_min': round(last.sorting_throughput_per_min, 2),
        'sr_pct': round(last.sorting_ratio_pct, 1), 'gs_pct': round(last.grasping_success_pct, 1),
        **{k: getattr(last.total, k) for k in ('spawned', *BUCKETS)}}
    figures = {'duration_min': args.duration_min, 'robot': args.robot,
               'placement_rate_per_min': args.placement_rate, 'exit_code': code,
               'plateau_min': plateau_min, 'nodes': nodes, 'metrics_messages': watch.messages,
               'invariant_holds': invariant, 'invariant_broken': watch.broken,
               'metrics': metrics,
               'ok': code == INTERRUPTED and invariant and all(n['ok'] for n in nodes.values())}
    if args.json:
        print(json.dumps(figures))
    else:
        print(f'soak: {args.robot}, PR {args.placement_rate:g}, {args.duration_min:g} min at '
              f'real time; exit {code}; plateau at {plateau_min:g} min')
        print(f'{"node":32} {"first":>8} {"plateau":>8} {"max after":>10} {"final":>8} '
              f'{"growth":>8}')
        for name, n in nodes.items():
            print(f'{name:32} {n["first_mb"]:8.1f} {n["plateau_mb"]:8.1f} '
                  f'{n["max_after_plateau_mb"]:10.1f} {n["final_mb"]:8.1f} '
                  f'{n["growth_pct"]:7.2f}%{"" if n["ok"] else "  GROWS"}')
        print(f'invariant spawned = sum of buckets in all {watch.messages} metrics messages: '
              f'{invariant} {watch.broken[:3]}')
        print(f'last metrics: {metrics}')
    return 0 if figures['ok'] else 1


if __name__ == '__main__':
    sys.exit(main())
