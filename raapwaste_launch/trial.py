"""The main job: one sorting trial of the full node graph, with progress and a final summary.

The trial is the launch description ``config/launch/sorting_trial.yaml`` with its settings
taken from the command line. The metrics node ends the launch when the trial's sim time is
over and writes the JSON report; this module prints its headline figures.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import re
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from raapwaste_launch.progress import LineSink, ProgressReport, is_terminal
from raapwaste_robots.line import line_members, station_name
from raapwaste_robots.loader import available_robots
from raapwaste_robots.selection import CELLS, MOTION_PROFILES
from raapwaste_runtime.paths import REPO
from raapwaste_runtime.quiet import VERBOSE_ENV
from raapwaste_runtime.scoped import environment

if TYPE_CHECKING:
    from raapwaste_launch.launcher import Launcher

TRIAL_DESCRIPTION = REPO / 'config' / 'launch' / 'sorting_trial.yaml'
ROBOTS = available_robots()
"""The robots of config/robots/ (the shipped configs)."""
GRIPPERS = ('vacuum', 'finger')
DETECTORS = ('ground_truth', 'perception')
MAX_LINE = 4
"""The most robots a line has: with 2 m between them, four fill the belt's 10 m."""


@dataclass(frozen=True)
class TrialOptions:
    """The settings of one trial (names match the launch description's ``settings``)."""

    robot: str = 'ur5e'
    gripper: str = 'vacuum'
    rule: str = 'spt'
    placement_rate_per_min: float = 20.0
    duration_s: float = 600.0
    seed: int = 1
    real_time_factor: float = 1.0
    """Sim time per wall time; ``MAX_REAL_TIME_FACTOR`` (0): as fast as the graph keeps up."""
    detector: str = 'ground_truth'
    report_dir: str = ''
    cell: str = ''
    """A cell of config/cells/; '' = the launch description's choice (the robot's own)."""
    motion_profile: str = 'default'

    @property
    def robots(self) -> tuple[str, ...]:
        """The robots of the line, upstream first (``--robot delta,ur5e``); one for a cell.

        Raises:
            ValueError: An unknown robot, or too many (:func:`check_line`).
        """
        return check_line('--robot', self.robot)

    def description_overrides(self) -> dict[str, Any]:
        """The settings this trial overrides in the launch description (all but an unset
        cell, which the description chooses for the robot)."""
        overrides = dict(asdict(self))
        if not self.cell:
            del overrides['cell']
        return overrides

    @staticmethod
    def from_args(args: argparse.Namespace) -> TrialOptions:
        report_dir = args.report_dir or str(
            REPO / 'runs' / time.strftime('%Y%m%d-%H%M%S') / f'{args.robot}-{args.rule}')
        return TrialOptions(
            robot=args.robot, gripper=args.gripper, rule=args.rule,
            placement_rate_per_min=args.placement_rate, duration_s=args.duration_s,
            seed=args.seed, real_time_factor=args.real_time_factor, detector=args.detector,
            report_dir=report_dir, cell=args.cell, motion_profile=args.motion_profile)

    def check(self, graph: bool = True) -> None:
        """Refuse bad values before any node starts; ``graph`` False skips the real-time factor
        (headless runs).

        Raises:
            ValueError: The message names the option and its allowed values.
        """
        from raapwaste_scheduler.rules import RULES

        for option, value in (('--duration-s', self.duration_s),
                              ('--placement-rate', self.placement_rate_per_min),
                              ('--real-time-factor', self.real_time_factor)):
            if not math.isfinite(value):
                raise ValueError(f'{option} must be a finite number, got {value}')
        if self.duration_s <= 0:
            raise ValueError(f'--duration-s must be > 0 s, got {self.duration_s}')
        if not 0 < self.placement_rate_per_min <= 120:
            raise ValueError('--placement-rate must be in (0, 120] objects/min, got '
                             f'{self.placement_rate_per_min}')
        if self.rule.lower() not in RULES:
            raise ValueError(f'--rule must be one of {", ".join(sorted(RULES))}, got '
                             f'{self.rule!r}')
        if not 0 <= self.seed <= 2 ** 31 - 1:  # the sim's declared range of `seed`
            raise ValueError(f'--seed must be in [0, 2147483647], got {self.seed}')
        check_line('--robot', self.robot)
        for option, value, allowed in (('--gripper', self.gripper, GRIPPERS),
                                       ('--detector', self.detector, DETECTORS),
                              ('--cell', self.cell or CELLS[0], CELLS),
                              ('--motion-profile', self.motion_profile, MOTION_PROFILES)):
            if value not in allowed:
                raise ValueError(f'{option} must be one of {", ".join(allowed)}, got {value!r}')
        if graph and not (self.real_time_factor == MAX_REAL_TIME_FACTOR
                          or 0 < self.real_time_factor <= 10):
            raise ValueError('--real-time-factor must be in (0, 10] or max (as fast as the '
                             f'graph keeps up), got {self.real_time_factor}')


MAX_REAL_TIME_FACTOR = 0.0
"""The sim's real-time factor 0: as fast as the paced graph keeps up."""


def check_line(option: str, robot: str) -> tuple[str, ...]:
    """The robots of ``robot`` (one, or a line joined by commas, upstream first).

    Raises:
        ValueError: A robot is unknown or the line too long (the message names ``option``).
    """
    robots = line_members(robot)
    for name in robots:
        if name not in ROBOTS:
            raise ValueError(f'{option} must be one of {", ".join(ROBOTS)}, or several of them '
                             f'joined by commas (a line, upstream first), got {robot!r}')
    if len(robots) > MAX_LINE:
        raise ValueError(f'{option}: a line has at most {MAX_LINE} robots, got {len(robots)} '
                         f'({robot!r})')
    return robots


def failure(text: str) -> tuple[str, float]:
    """``--fail-robot robot1@300`` → ('robot1', 300.0)."""
    name, _, t_s = text.partition('@')
    try:
        return name.strip(), float(t_s)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: ROBOT@T, e.g. robot1@300') from None


def check_failures(robots: tuple[str, ...], failures: Mapping[str, float]) -> dict[str, float]:
    """The failures to inject, ``{robot<k>: sim time s}``, checked against the line.

    Raises:
        ValueError: A failure names no robot of the line, or its time is not a number >= 0.
    """
    names = [station_name(k, len(robots)) for k in range(len(robots))]
    for name, t_s in failures.items():
        if len(robots) < 2 or name not in names:
            raise ValueError(f'--fail-robot {name}: names a robot of a line: '
                             f'{", ".join(names) if len(robots) > 1 else "(no line)"}')
        if not (math.isfinite(t_s) and t_s >= 0.0):
            raise ValueError(f'--fail-robot {name}@{t_s}: the time must be a number >= 0 s')
    return {name: float(t_s) for name, t_s in failures.items()}


def check_view(options: TrialOptions) -> None:
    """Raises ValueError for ``--view`` with a line: the live view shows one robot."""
    if len(options.robots) > 1:
        raise ValueError(f'--view with --robot {options.robot}: the live view shows one '
                         "robot; a line's is not built yet")


def real_time_factor(text: str) -> float:
    """``--real-time-factor``: a number, or ``max``."""
    return MAX_REAL_TIME_FACTOR if text.strip().lower() == 'max' else float(text)


def add_trial_arguments(parser: argparse.ArgumentParser) -> None:
    default = TrialOptions()
    parser.add_argument('--robot', default=default.robot,
                        help=f'the robot: {", ".join(ROBOTS)}; or a line of them along the '
                             'belt, upstream first, joined by commas (ur5e,ur5e; delta,ur5e)')
    parser.add_argument('--gripper', choices=GRIPPERS, default=default.gripper)
    parser.add_argument('--rule', default=default.rule, type=str.lower,
                        help='scheduling rule: fifo, spt, lifo, sspt, lpt, sd, ld, slack, '
                             'lookahead (any case)')
    parser.add_argument('--placement-rate', type=float, default=default.placement_rate_per_min,
                        help='objects placed on the belt per minute (Poisson), default 20')
    parser.add_argument('--duration-s', type=float, default=default.duration_s,
                        help='trial length in sim seconds, default 600')
    parser.add_argument('--seed', type=int, default=default.seed)
    parser.add_argument('--real-time-factor', type=real_time_factor,
                        default=default.real_time_factor,
                        help='sim time per wall time, (0, 10], or max: as fast as the graph '
                             'keeps up (the sim waits for the slowest node, lock-step)')
    parser.add_argument('--detector', choices=DETECTORS, default=default.detector,
                        help='ground_truth (detections from the sim state) or perception '
                             '(camera images through raapwaste_perception)')
    parser.add_argument('--cell', choices=CELLS, default=default.cell,
                        help="cell layout (config/cells/); default the robot's own, 'shared': "
                             'the one cell every robot reaches')
    parser.add_argument('--motion-profile', choices=MOTION_PROFILES,
                        default=default.motion_profile,
                        help="the robot's rate limits: default, or conservative (the limits of "
                             'the figures before the per-robot cells)')
    parser.add_argument('--report-dir', default='',
                        help='where the report goes (default runs/<time>/<robot>-<rule>)')
    parser.add_argument('--fail-robot', type=failure, action='append', default=[],
                        metavar='ROBOT@T',
                        help="in a line, kill robot ROBOT's stack (robot1, robot2, ...) at sim "
                             'time T s: its claims lapse and the others go on (repeatable)')
    parser.add_argument('--view', action='store_true',
                        help='serve the live view in Foxglove on ws://127.0.0.1:8765 (layout: '
                             'config/foxglove/raapwaste.json)')
    parser.add_argument('--verbose', action='store_true',
                        help="show the libraries' own output (pybullet's banner and URDF "
                             'warnings) and rcutils\' full log lines')


def summary(report: dict[str, Any]) -> str:
    metrics = report.get('metrics', report)
    return (f"ST {metrics['sorting_throughput_per_min']:.1f}/min   "
            f"SR {metrics['sorting_ratio_pct']:.1f} %   "
            f"GS {metrics['grasping_success_pct']:.1f} %")


def line_summary(line: dict[str, Any]) -> str:
    """A line's figures in a few lines: each robot's ST and placed pieces, what the claiming
    did, and the robots that failed."""
    rows = [f"  {name} ({r['robot']}, {r['offset_m']:g} m): ST {r['st_per_min']:.1f}/min, "
            f"{r['placed_correct']} placed right, {r['placed_wrong_bin']} in a wrong bin"
            for name, r in line['robots'].items()]
    failures = ', '.join(f"{f['robot']} at {f['t_s']:.1f} s" for f in line.get('failures', []))
    return '\n'.join([
        'line:', *rows,
        f"  picked twice {line['picked_twice']}, claims lost {line['claims_lost']} "
        f"(taken over {line.get('claims_taken_over', 0)}), claims lapsed "
        f"{line['claims_lapsed']}" + (f'; failed: {failures}' if failures else '')])


# The metrics node's progress line, '<t> of <duration> s: <counts>; ST ..., SR ..., GS ...',
# and its last, 'trial over at <t> s: ST ..., SR ..., GS ...' (printed, not taken).
_PROGRESS_LINE = re.compile(r'(\d+(?:\.\d+)?) of \d+(?:\.\d+)? s: [^;]*; (.*)$')
_LAST_LINE = re.compile(r'trial over at (\d+(?:\.\d+)?) s: (.*)$')
PROGRESS_NODE = 'raapwaste_metrics'


def progress_hook(progress: ProgressReport) -> Callable[[str, str], bool]:
    """A launcher line hook that moves the bar on the metrics node's progress lines (and takes
    them: on a terminal the bar says it)."""
    def hook(name: str, line: str) -> bool:
        if name != PROGRESS_NODE:
            return False
        for pattern, taken in ((_PROGRESS_LINE, progress.is_bar), (_LAST_LINE, False)):
            match = pattern.search(line)
            if match is not None:
                progress.update_to(float(match.group(1)), match.group(2))
                return taken
        return False
    return hook


def failure_hook(launcher: Launcher, failures: Mapping[str, float], period_s: float,
                 inner: Callable[[str, str], bool] | None) -> Callable[[str, str], bool]:
    """A launcher line hook that kills a robot's nodes once the metrics node's progress line
    (every sim second) passes its failure time; it shows the progress lines every
    ``period_s`` only, and hands each line on to ``inner``."""
    due = dict(failures)
    shown = [0.0]

    def hook(name: str, line: str) -> bool:
        match = _PROGRESS_LINE.search(line) if name == PROGRESS_NODE else None
        if match is None:
            return inner(name, line) if inner is not None else False
        t_s = float(match.group(1))
        for robot, at_s in list(due.items()):
            if t_s >= at_s:
                del due[robot]
                launcher.kill(robot)
        taken = inner(name, line) if inner is not None else False
        if taken or period_s <= 0.0 or t_s + 1e-9 < shown[0] + period_s:
            return True
        shown[0] = t_s
        return False
    return hook


def run_trial(options: TrialOptions, description: Path = TRIAL_DESCRIPTION,
              verbose: bool = False, view: bool = False,
              failures: Mapping[str, float] | None = None) -> int:
    """Launch the trial's graph, wait for its end, print the figures; the exit code.

    On a terminal a bar shows the trial's sim time, its ETA and the figures so far, and the
    nodes' lines scroll above it; elsewhere the metrics node's line each minute of sim time
    says the same. ``verbose``: the libraries' own output too (``RAAPWASTE_VERBOSE``).
    ``view``: the graph gets the node ``raapwaste_viewer`` (the live view in Foxglove).
    ``failures``: in a line, robots whose nodes are killed (``robot1``) at a sim time (s).
    """
    with environment(**{VERBOSE_ENV: '1'}) if verbose else contextlib.nullcontext():
        return _run_trial(options, description, view, failures or {})


def _run_trial(options: TrialOptions, description: Path, view: bool = False,
               failures: Mapping[str, float] | None = None) -> int:
    from raapwaste_launch.description import LaunchDescriptionError, load_description
    from raapwaste_launch.launcher import Launcher, LaunchExit

    terminal = is_terminal(sys.stdout)
    try:
        options.check()
        if view:
            check_view(options)
        overrides = options.description_overrides()
        overrides['camera_enabled'] = options.detector == 'perception'
        overrides['view'] = view
        failures = check_failures(options.robots, failures or {})
        if terminal:  # the bar's steps: a hundred over the trial, at most one a sim second
            overrides['progress_period_s'] = max(1.0, options.duration_s / 100.0)
        graph = load_description(description, overrides)
        period_s = float(graph.settings['progress_period_s'])
        if failures:  # the failures' clock: the metrics node's progress, every sim second
            overrides['progress_period_s'] = 1.0
            graph = load_description(description, overrides)
    except (LaunchDescriptionError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return int(LaunchExit.BAD_DESCRIPTION)
    report_dir = Path(options.report_dir)
    report_dir.mkdir(parents=True, exist_ok=True)
    speed = ('as fast as the graph keeps up' if options.real_time_factor == MAX_REAL_TIME_FACTOR
             else f'real-time factor {options.real_time_factor:g}')
    print(f'RaapWaste trial: {options.robot} + {options.gripper}, rule {options.rule}, '
          f'PR {options.placement_rate_per_min:g}/min, {options.duration_s:g} s sim time '
          f'({speed}), seed {options.seed}, detector {options.detector}', flush=True)
    if terminal:
        progress = ProgressReport(options.duration_s, 'trial', 's sim', sys.stdout)
        launcher = Launcher(graph, out=LineSink(progress, terminal=True))
        launcher.line_hook = progress_hook(progress)
    else:
        launcher = Launcher(graph)
    if failures:
        launcher.line_hook = failure_hook(launcher, failures, period_s, launcher.line_hook)
    try:
        code = int(launcher.run())
    finally:
        if terminal:
            progress.close()
    report_path = report_dir / 'report.json'
    if code == 0 and report_path.exists():
        report = json.loads(report_path.read_text())
        from raapwaste_launch.report_plots import draw_report
        pictures = draw_report(report, report_dir)
        print(f'\nresult: {summary(report)}\nreport: {report_path}', flush=True)
        if report.get('line'):
            print(line_summary(report['line']), flush=True)
        if pictures:
            print(f'pictures: {", ".join(str(p) for p in pictures)}', flush=True)
        pacing = report.get('pacing') or {}
        if pacing:
            lags = {name: node['max_lag_s'] for name, node in pacing.get('nodes', {}).items()}
            print(f'pacing: largest lag per node {lags} s (bound {pacing["max_lag_bound_s"]} s), '
                  f'{pacing.get("late_plans", 0)} late plans, real-time factor reached '
                  f'{report.get("real_time_factor_reached")}', flush=True)
        contacts = (report.get('robot_cell_contacts') or {}).get('count', 0)
        if contacts:
            first = report['robot_cell_contacts']['first'][:1]
            print(f'trial FAILED: the robot touched the cell {contacts} times (first: {first})',
                  file=sys.stderr)
            return int(LaunchExit.CELL_CONTACT)
        if not report.get('valid', True):
            print('trial NOT VALID: a node fell silent and the graph did not keep pace; its '
                  "figures are the machine's, not the cell's", file=sys.stderr)
            return int(LaunchExit.NOT_VALID)
        return 0
    print(f'\ntrial failed (exit {code}); no report at {report_path}', file=sys.stderr)
    return code or 1
