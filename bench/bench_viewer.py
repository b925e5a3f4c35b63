"""Benchmark: what the live view in Foxglove costs the trial, in real-time factor.

The same trial (UR5e, SPT, PR 20, seed 1, ``--real-time-factor max``: as fast as the paced
graph keeps up) runs without and with the view (``raapwaste run --view``: the node
``raapwaste-viewer`` serving ws://127.0.0.1), alternating, ``--repeats`` times each; the figure
is the drop of the median real-time factor reached (the target: at most 10 %). No client is
connected: the view's cost without one is what every ``--view`` run pays (the view builds only
what a client subscribes to); ``--mode headless --client`` measures the view fed in process with
a client watching every channel, where the encoding is the trial's own cost.

Usage: python -m bench.bench_viewer [--duration-s 60] [--repeats 2] [--mode graph|headless]
       [--client] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import json
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from raapwaste_launch.trial import MAX_REAL_TIME_FACTOR, TrialOptions


def graph_factor(duration_s: float, view: bool, folder: Path) -> float:
    from raapwaste_launch.trial import run_trial

    options = TrialOptions(duration_s=duration_s, real_time_factor=MAX_REAL_TIME_FACTOR,
                           report_dir=str(folder))
    with contextlib.redirect_stdout(io.StringIO()):
        code = run_trial(options, view=view)
    report_path = folder / 'report.json'
    if code not in (0, 4) or not report_path.exists():
        raise RuntimeError(f'the trial (view {view}) exited {code}')
    if code == 4:  # the machine did not keep the graph paced: its factor says little
        print(f'warning: the trial (view {view}) is not valid: the graph did not keep pace',
              file=sys.stderr)
    return float(json.loads(report_path.read_text())['real_time_factor_reached'])


def watch_everything(port: int, stop: threading.Event) -> None:
    """A Foxglove client that subscribes to every channel and reads all it is sent."""
    from websockets.sync.client import connect

    with connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1']) as ws:
        subscribed: set[int] = set()
        while not stop.is_set():
            try:
                frame = ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            if isinstance(frame, str) and json.loads(frame).get('op') == 'advertise':
                ids = [c['id'] for c in json.loads(frame)['channels']
                       if c['id'] not in subscribed]
                subscribed.update(ids)
                ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': i, 'channelId': i} for i in ids]}))


def headless_factor(duration_s: float, view: bool, folder: Path,
                    client: bool = False) -> float:
    from raapwaste_launch.headless import run_headless_trial, trial_view

    options = TrialOptions(duration_s=duration_s, report_dir='')
    cell_view = trial_view(options, port=0) if view else None
    stop = threading.Event()
    watcher = None
    if cell_view is not None and client:
        watcher = threading.Thread(target=watch_everything, args=(cell_view.port, stop))
        watcher.start()
        time.sleep(1.0)  # subscribed before the trial starts
    try:
        report = run_headless_trial(options, 0.0, view=cell_view)
    finally:
        stop.set()
        if watcher is not None:
            watcher.join()
        if cell_view is not None:
            cell_view.close()
    return float(report['run']['real_time_factor'])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration-s', type=float, default=60.0)
    parser.add_argument('--repeats', type=int, default=2)
    parser.add_argument('--mode', choices=('graph', 'headless'), default='graph')
    parser.add_argument('--client', action='store_true',
                        help='headless: a client watches every channel during the trial')
    parser.add_argument('--json', action='store_true')
    args = parser.parse_args(argv)
    measure = (graph_factor if args.mode == 'graph' else
               functools.partial(headless_factor, client=args.client))
    factors: dict[str, list[float]] = {'without': [], 'with': []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            for name in ('without', 'with'):
                factors[name].append(measure(args.duration_s, name == 'with',
                                             Path(tmp) / f'{name}-{i}'))
    without, with_view = (statistics.median(factors[k]) for k in ('without', 'with'))
    cost_pct = 100.0 * (without - with_view) / without
    result = {'mode': args.mode, 'client': args.client, 'duration_s': args.duration_s,
              'factors': factors,
              'median_without': without, 'median_with': with_view, 'cost_pct': cost_pct,
              'target_pct': 10.0, 'met': cost_pct <= 10.0}
    if args.json:
        print(json.dumps(result, sort_keys=True))
        return 0
    print(f'{args.mode} trial, {args.duration_s:g} s sim, real-time factor reached '
          f'(median of {args.repeats}):')
    print(f"  without the view {without:6.2f}   {factors['without']}")
    print(f"  with the view    {with_view:6.2f}   {factors['with']}")
    print(f"  cost {cost_pct:+.1f} % (target <= 10 %): {'met' if result['met'] else 'NOT met'}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
