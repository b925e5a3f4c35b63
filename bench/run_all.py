"""Run every benchmark of ``bench/`` (or the ones named) and print their tables.

    ./raapwaste bench                 # all, readable tables
    ./raapwaste bench robots --json   # bench_robots.py only, one JSON object {name: figures}
    ./raapwaste bench soak            # the hour-long soak, which only runs when named
    ./raapwaste bench rules           # the rules against the clairvoyant bound (hours)
    ./raapwaste bench line            # lines of two robots against one (an hour or more)
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parent
LONG = ('soak', 'rules', 'line')
"""Benchmarks of an hour or more: run only when named."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('names', nargs='*', help='benchmarks to run (robots, scheduler, ...)')
    parser.add_argument('--json', action='store_true', help='one JSON object on stdout')
    args = parser.parse_args(argv)
    available = {p.stem.removeprefix('bench_'): p for p in sorted(BENCH.glob('bench_*.py'))}
    unknown = sorted(set(args.names) - set(available))
    if unknown:
        print(f'error: unknown benchmarks {unknown}; available: {sorted(available)}',
              file=sys.stderr)
        return 2
    chosen = args.names or [name for name in available if name not in LONG]
    results: dict[str, object] = {}
    failed = []
    for name in chosen:
        cmd = [sys.executable, '-m', f'bench.{available[name].stem}'] + (
            ['--json'] if args.json else [])
        if not args.json:
            print(f'== {name} ==', flush=True)
        done = subprocess.run(cmd, stdout=subprocess.PIPE if args.json else None, text=True,
                              cwd=BENCH.parent)
        if done.returncode != 0:
            failed.append(name)
            continue
        if args.json:
            results[name] = json.loads(done.stdout)
    if args.json:
        print(json.dumps(results))
    if failed:
        print(f'error: benchmarks failed: {failed}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
