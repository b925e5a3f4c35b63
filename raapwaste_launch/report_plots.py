"""A trial in pictures: the timeline PNG and ST and SR over sim time, from a report's
``timeline`` section (:mod:`raapwaste_sim.timeline`).

``timeline.png``: above, the pieces, packed into as few lanes as their pickable windows allow (a
bar per window, coloured by material; a piece that never came in reach is a tick at its spawn),
with a green triangle where it was grasped, a red cross where a grasp missed it, a square where it
landed in a bin (filled: its material's bin; hollow: the wrong one), an orange triangle where it
was dropped, an orange diamond where it was pushed into a bin without a grasp, and a black X where
it rode off the belt's end. Below, one lane per robot of the line: its segments as the executor
sent them (approach, tracking, retreat, transfer to the bin, release). ``metrics.png``: ST and SR
over sim time.

Long trials are cut into rows of ``ROW_S`` sim seconds, so a 600 s trial stays readable on a
page: a 0.4 s tracking segment is still a visible bar.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use('Agg')  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from raapwaste_launch.palette import MATERIAL_RGB, UNKNOWN_RGB  # noqa: E402
from raapwaste_robots import load_cell  # noqa: E402
from raapwaste_robots.line import line_material_bins, station_values  # noqa: E402
from raapwaste_robots.loader import SHARED_CELL  # noqa: E402

ROW_S = 120.0
"""Sim seconds per row of the timeline."""
SEGMENT_KINDS = {  # the plan's segment names -> the lane's kinds
    'approach': 'approach', 'tracking': 'tracking', 'retreat': 'retreat',
    'pre_place': 'transfer', 'place_approach': 'release', 'place_retreat': 'release',
    'home': 'home'}
SEGMENT_COLOURS = {'approach': '#4c72b0', 'tracking': '#dd8452', 'retreat': '#55a868',
                   'transfer': '#8172b3', 'release': '#c44e52', 'home': '#bdbdbd'}
TIMELINE_PNG = 'timeline.png'
METRICS_PNG = 'metrics.png'


def pack_lanes(intervals: Sequence[tuple[float, float]], gap_s: float = 0.3) -> list[int]:
    """A lane for each interval such that no two in a lane overlap (greedy, by start)."""
    order = sorted(range(len(intervals)), key=lambda i: intervals[i][0])
    ends: list[float] = []
    lanes = [0] * len(intervals)
    for i in order:
        start, end = intervals[i]
        for lane, last in enumerate(ends):
            if last + gap_s <= start:
                ends[lane] = end
                lanes[i] = lane
                break
        else:
            lanes[i] = len(ends)
            ends.append(end)
    return lanes


def _piece_interval(piece: Mapping[str, Any], robot: str) -> tuple[float, float]:
    """The span of a piece's lane: its window and every mark of its story (a piece lost off the
    belt is marked where it passed out of reach: the ride to the belt's end tells nothing)."""
    window = (piece.get('windows_s') or {}).get(robot)
    times = [*piece['grasped_t_s'], *piece['missed_t_s'],
             *(window if window is not None else [piece['spawned_t_s']])]
    if piece.get('end_t_s') is not None and piece.get('end') != 'left_belt':
        times.append(piece['end_t_s'])
    return (min(times), max(times))


def _draw_row(ax: Axes, timeline: Mapping[str, Any], t0: float, t1: float,
              lanes: list[int], intervals: list[tuple[float, float]], robots: list[str],
              right_bins: Mapping[str, tuple[str, ...]]) -> None:
    n_lanes = max(lanes, default=-1) + 1
    first_robot = robots[0] if robots else ''
    robot_y = {name: -1.2 - 1.1 * i for i, name in enumerate(robots)}
    for piece, lane, span in zip(timeline['pieces'], lanes, intervals):
        y = n_lanes - 1 - lane
        colour = MATERIAL_RGB.get(piece['material'], UNKNOWN_RGB)
        ax.plot(span, [y, y], color=colour, linewidth=0.8, linestyle=':', zorder=1)
        window = (piece.get('windows_s') or {}).get(first_robot)
        if window is not None:
            ax.barh(y, window[1] - window[0], left=window[0], height=0.6, color=colour,
                    alpha=0.55, edgecolor=colour, linewidth=0.6)
            if t0 <= window[0] < t1:
                ax.text(window[0], y + 0.36, str(piece['object_id']), fontsize=6,
                        color='#333333', va='bottom', ha='left', clip_on=True)
        else:
            ax.plot([piece['spawned_t_s']], [y], marker='|', color=colour, markersize=7)
        for t in piece['grasped_t_s']:
            ax.plot([t], [y], marker='^', color='#1a9641', markersize=6, zorder=4)
        for t in piece['missed_t_s']:
            ax.plot([t], [y], marker='x', color='#d7191c', markersize=7, mew=1.8, zorder=4)
        end, end_t = piece.get('end'), piece.get('end_t_s')
        if end == 'placed' and end_t is not None:
            right = piece.get('bin_name') in right_bins.get(piece['material'], ())
            ax.plot([end_t], [y], marker='s', markersize=5, zorder=4, color='#1a9641',
                    markerfacecolor='#1a9641' if right else 'none')
        elif end == 'dropped' and end_t is not None:
            ax.plot([end_t], [y], marker='v', color='#fd8d3c', markersize=6, zorder=4)
        elif end == 'pushed_into_bin' and end_t is not None:
            ax.plot([end_t], [y], marker='D', color='#fd8d3c', markersize=5, zorder=4)
        elif end == 'left_belt':
            ax.plot([span[1]], [y], marker='X', color='black', markersize=7, zorder=4)
    for robot in timeline['robots']:
        y = robot_y[robot['name']]
        for seg in robot['segments']:
            if seg['end_t_s'] < t0 or seg['start_t_s'] > t1:
                continue
            kind = SEGMENT_KINDS.get(seg['name'], 'home')
            ax.barh(y, seg['end_t_s'] - seg['start_t_s'], left=seg['start_t_s'], height=0.8,
                    color=SEGMENT_COLOURS[kind], edgecolor='white', linewidth=0.4)
    for t in timeline.get('unattributed_misses_t_s', []):
        ax.plot([t], [robot_y.get(first_robot, -1.2) + 0.6], marker='x', color='#d7191c',
                markersize=6)
    ax.set_xlim(t0, t1)
    ax.set_ylim(min(robot_y.values(), default=-1.2) - 0.7, max(n_lanes, 1) - 0.2)
    ticks = [n_lanes - 1 - lane for lane in range(n_lanes)] + list(robot_y.values())
    labels = [f'pieces {lane + 1}' for lane in range(n_lanes)] + list(robot_y)
    ax.set_yticks(ticks, labels, fontsize=8)
    ax.axhline(-0.6, color='#999999', linewidth=0.8)
    ax.grid(axis='x', color='#e0e0e0', linewidth=0.6)
    ax.set_axisbelow(True)
    ax.tick_params(axis='x', labelsize=8)


def draw_timeline(report: Mapping[str, Any], path: Path, row_s: float = ROW_S) -> Path:
    """The timeline PNG of ``report`` (which has a ``timeline`` section)."""
    timeline = report['timeline']
    robots = [r['name'] for r in timeline['robots']]
    duration = float(timeline['duration_s'])
    intervals = [_piece_interval(p, robots[0] if robots else '') for p in timeline['pieces']]
    lanes = pack_lanes(intervals)
    n_lanes = max(lanes, default=-1) + 1
    rows = max(1, math.ceil(duration / row_s - 1e-9))
    row_height = 0.32 * (n_lanes + 1.4 * len(robots)) + 0.7
    fig, axes = plt.subplots(rows, 1, figsize=(16, rows * row_height + 1.4), squeeze=False)
    # the trial's cells (config/cells/; a line's, one per robot): material -> its bins
    cells = station_values(str(report.get('trial', {}).get('cell') or SHARED_CELL),
                           max(len(robots), 1), 'cell')
    right_bins = line_material_bins([load_cell(name=name) for name in cells])
    for i, ax in enumerate(axes[:, 0]):
        t0 = i * row_s
        _draw_row(ax, timeline, t0, t0 + row_s if rows > 1 else max(duration, 1e-3), lanes,
                  intervals, robots, right_bins)
        if i == rows - 1:
            ax.set_xlabel('sim time [s]', fontsize=9)
    fig.suptitle(_title(report, 'timeline'), fontsize=11, y=0.995)
    handles: list[Any] = [Patch(color=c, alpha=0.55, label=f'{m}: pickable window')
                          for m, c in MATERIAL_RGB.items()]
    handles += [Line2D([], [], marker='^', color='#1a9641', ls='', label='grasped'),
                Line2D([], [], marker='x', color='#d7191c', ls='', mew=1.8, label='missed'),
                Line2D([], [], marker='s', color='#1a9641', ls='', label='in its bin'),
                Line2D([], [], marker='s', color='#1a9641', markerfacecolor='none', ls='',
                       label='wrong bin'),
                Line2D([], [], marker='v', color='#fd8d3c', ls='', label='dropped'),
                Line2D([], [], marker='D', color='#fd8d3c', ls='',
                       label='pushed into a bin, never grasped'),
                Line2D([], [], marker='X', color='black', ls='',
                       label='lost: out of reach, off the belt')]
    handles += [Patch(color=SEGMENT_COLOURS[k], label=k) for k in
                ('approach', 'tracking', 'retreat', 'transfer', 'release', 'home')]
    height_in = rows * row_height + 1.4
    fig.legend(handles=handles, loc='lower center', ncol=8, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0, 0.55 / height_in, 1, 1 - 0.3 / height_in))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_metrics(report: Mapping[str, Any], path: Path) -> Path:
    """ST and SR over sim time (the ``samples`` of the report's timeline)."""
    samples = report['timeline']['samples']
    t = [s['t_s'] for s in samples]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(t, [s['st_per_min'] for s in samples], color='#1f77b4', label='ST [/min]')
    ax.set_xlabel('sim time [s]')
    ax.set_ylabel('ST: sorted per minute', color='#1f77b4')
    ax.set_ylim(bottom=0)
    ax.grid(color='#e6e6e6')
    twin = ax.twinx()
    twin.plot(t, [s['sr_pct'] for s in samples], color='#d62728', label='SR [%]')
    twin.set_ylabel('SR: % of detected with a plan executed', color='#d62728')
    twin.set_ylim(0, 105)
    metrics = report.get('metrics', {})
    if metrics:
        ax.set_title(f"{_title(report, 'ST and SR over the trial')}\nfinal: ST "
                     f"{metrics['sorting_throughput_per_min']:.1f}/min, SR "
                     f"{metrics['sorting_ratio_pct']:.1f} %, GS "
                     f"{metrics['grasping_success_pct']:.1f} %", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _title(report: Mapping[str, Any], what: str) -> str:
    trial = report.get('trial', {})
    if not trial:
        return what
    pr = float(trial.get('placement_rate_per_min', 0.0))
    return (f"{what}: {trial.get('robot')} + {trial.get('gripper')}, rule "
            f"{str(trial.get('rule', '')).upper()}, PR {pr:g}/min, seed {trial.get('seed')}")


def draw_report(report: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Both pictures of a report into ``out_dir``; none for a report without a timeline."""
    if 'timeline' not in report:
        return []
    return [draw_timeline(report, out_dir / TIMELINE_PNG),
            draw_metrics(report, out_dir / METRICS_PNG)]
