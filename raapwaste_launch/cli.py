"""``raapwaste``: the command line of RaapWaste.

    raapwaste run [--robot ur5e|delta|gantry] [--rule SPT] [--duration-s 600] ...
    raapwaste launch config/launch/sorting_trial.yaml [--set robot=delta ...]
    raapwaste record ... / raapwaste replay ...   (MCAP bags)
    raapwaste sweep ... / raapwaste headless ...   (grids of trials; one trial without DDS)
    raapwaste report RUN_DIR|BAG   (a trial's timeline and ST/SR pictures)

Each command returns an exit code and reports an error in one line, not a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import yaml

from raapwaste_runtime.paths import REPO

DEFAULT_TRIAL = REPO / 'config' / 'launch' / 'sorting_trial.yaml'


def _settings(pairs: Sequence[str]) -> dict[str, object]:
    out: dict[str, object] = {}
    for pair in pairs:
        key, sep, value = pair.partition('=')
        if not sep or not key:
            raise ValueError(f'--set wants name=value, got {pair!r}')
        out[key] = yaml.safe_load(value)
    return out


def cmd_launch(args: argparse.Namespace) -> int:
    from raapwaste_launch.description import LaunchDescriptionError, load_description
    from raapwaste_launch.launcher import Launcher, LaunchExit

    try:
        description = load_description(Path(args.description), _settings(args.set))
    except (LaunchDescriptionError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return int(LaunchExit.BAD_DESCRIPTION)
    return int(Launcher(description).run())


def cmd_run(args: argparse.Namespace) -> int:
    from raapwaste_launch.headless import add_seed_bound
    from raapwaste_launch.trial import TrialOptions, run_trial

    options = TrialOptions.from_args(args)
    code = run_trial(options, verbose=args.verbose, view=args.view,
                     failures=dict(args.fail_robot))
    report = Path(options.report_dir) / 'report.json'
    if code == 0 and report.exists():
        bound = add_seed_bound(report, options)['bound']
        if bound is None:  # a line's: the bound is one robot's
            return code
        print(f"clairvoyant bound of the seed's stream: {bound['per_min']:.1f}/min, efficiency "
              f"{bound['efficiency']}", flush=True)
    return code


# Commands whose own parser takes every argument after the command's name; each imports its
# module when it runs, so `raapwaste run` does not load the bag or sweep code.
def _record(argv: list[str]) -> int:
    from raapwaste_bags.cli import record_main

    return record_main(argv)


def _replay(argv: list[str]) -> int:
    from raapwaste_bags.cli import replay_main

    return replay_main(argv)


def _sweep(argv: list[str]) -> int:
    from raapwaste_launch.sweep import sweep_main

    return sweep_main(argv)


def _report(argv: list[str]) -> int:
    from raapwaste_launch.report_cli import report_main

    return report_main(argv)


def _headless(argv: list[str]) -> int:
    from raapwaste_launch.headless import main as headless_main

    return headless_main(argv)


def _train_perception(argv: list[str]) -> int:
    from raapwaste_perception.train_classifier import main as train_main

    # 'raapwaste train-perception PATH ...' trains on a LabelMe folder; 'sim' on the sim
    return train_main(argv if argv[:1] == ['sim'] or argv[:1] == ['labelme']
                      or argv[:1] in (['-h'], ['--help']) else ['labelme', *argv])


DELEGATED: dict[str, tuple[Callable[[list[str]], int], str]] = {
    'record': (_record, 'record topics to an MCAP bag'),
    'replay': (_replay, 'replay an MCAP bag into the graph'),
    'sweep': (_sweep, 'run a grid of trials, CSV and plots'),
    'report': (_report, "redraw a trial's timeline and ST/SR pictures from its report or a "
               'bag'),
    'headless': (_headless, 'run one trial in one process without DDS (same libraries, for '
                 'speed)'),
    'train-perception': (_train_perception, 'retrain the material classifier: PATH (a LabelMe '
                         'folder of real images, e.g. cdw_stacked) or sim'),
}


def _delegate(command: str, argv: Sequence[str]) -> int:
    return int(DELEGATED[command][0](list(argv)))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='raapwaste', description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest='command')

    run = sub.add_parser('run', help='run a sorting trial (the main job; defaults: UR5e, '
                                     'vacuum, SPT, PR 20/min, 600 s of sim time)')
    from raapwaste_launch.trial import add_trial_arguments
    add_trial_arguments(run)
    run.set_defaults(func=cmd_run)

    launch = sub.add_parser('launch', help='bring up a graph from a YAML launch description')
    launch.add_argument('description', nargs='?', default=str(DEFAULT_TRIAL))
    launch.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='override a setting of the description')
    launch.set_defaults(func=cmd_launch)

    for name, (_, text) in DELEGATED.items():
        sub.add_parser(name, help=text, add_help=False)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in DELEGATED:
        try:
            return _delegate(argv[0], argv[1:])
        except KeyboardInterrupt:
            return 130
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        return 130
    except (ImportError, OSError, ValueError) as err:
        print(f'error: {args.command}: {err}', file=sys.stderr)
        return 1
