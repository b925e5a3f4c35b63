"""``raapwaste record`` and ``raapwaste replay``: the command lines of the bag nodes.

Both return an exit code (0 done, 1 failed, 2 bad configuration) with a one-line error instead
of a traceback. Arguments after ``--ros-args`` go to ROS unchanged (remaps, parameter files).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from raapwaste_runtime.node_main import EXIT_BAD_CONFIG, EXIT_FAILED, EXIT_OK, run_node
from raapwaste_runtime.paths import CONFIG_DIR

DEFAULT_RECORD_CONFIG = CONFIG_DIR / 'record.yaml'


def _split_ros_args(argv: Sequence[str] | None) -> tuple[list[str], list[str]]:
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ['--']:
        args = args[1:]  # `raapwaste record -- -o out`: options after the separator are ours
    if '--ros-args' in args:
        i = args.index('--ros-args')
        return args[:i], args[i + 1:]
    return args, []


def _parameter(name: str, value: Any) -> Any:
    from rclpy.parameter import Parameter

    return Parameter(name, value=value)


def record_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='raapwaste record',
        description='Record topics of the graph to a rosbag2 MCAP bag (Ctrl-C to stop).')
    parser.add_argument('-o', '--output', help='bag folder to create (must not exist)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='topics to record (default: config/record.yaml)')
    parser.add_argument('-a', '--all', action='store_true', help='record every topic')
    parser.add_argument('--config', type=Path,
                        default=DEFAULT_RECORD_CONFIG if DEFAULT_RECORD_CONFIG.is_file() else None,
                        help='ROS parameter file of the recorder (default: %(default)s)')
    parser.add_argument('--no-config', action='store_true', help='use no parameter file')
    parser.add_argument('--compression', choices=('zstd', 'lz4', 'none'))
    parser.add_argument('--max-duration-s', type=float, metavar='S',
                        help='stop once the bag spans this long (recording clock); '
                             'default: until Ctrl-C')
    clock = parser.add_mutually_exclusive_group()
    clock.add_argument('--sim-time', dest='sim_time', action='store_true', default=None,
                       help='stamp messages with /clock (the graph\'s sim time)')
    clock.add_argument('--wall-time', dest='sim_time', action='store_false',
                       help='stamp messages with the wall clock')
    return parser


def record_main(argv: Sequence[str] | None = None) -> int:
    """``raapwaste record [options] [--ros-args ...]``; returns the exit code."""
    own, ros = _split_ros_args(argv)
    args = record_parser().parse_args(own)
    ros_args = ['raapwaste-record', '--ros-args']
    if args.config is not None and not args.no_config:
        if not args.config.is_file():
            print(f'error: --config {args.config}: no such file', file=sys.stderr)
            return EXIT_BAD_CONFIG
        ros_args += ['--params-file', str(args.config)]
    ros_args += ros
    overrides: list[tuple[str, Any]] = []
    if args.output:
        overrides.append(('output', args.output))
    if args.topics:
        overrides.append(('topics', list(args.topics)))
    if args.all:
        overrides.append(('all_topics', True))
    if args.compression:
        overrides.append(('compression', args.compression))
    if args.sim_time is not None:
        overrides.append(('use_sim_time', args.sim_time))
    if args.max_duration_s is not None:
        overrides.append(('max_duration_s', args.max_duration_s))
    nodes: list[Any] = []

    def make_node() -> Any:
        from raapwaste_bags.record_node import RecorderNode

        nodes.append(RecorderNode([_parameter(k, v) for k, v in overrides]))
        return nodes[-1]

    try:
        code = run_node(make_node, ros_args, threads=2)
    finally:
        # Close even if spinning died of an error: metadata.yaml must be written.
        metadata = nodes[0].close_bag() if nodes else None
        if nodes:
            metadata = nodes[0].writer.metadata() if metadata is None else metadata
    if nodes and code == EXIT_OK:
        print(f'recorded {metadata.message_count} messages on {len(metadata.topics)} topics '
              f'to {nodes[0].config.output}')
    return code


def replay_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='raapwaste replay',
        description='Play a bag into the graph on its own timeline, with /clock from the bag.')
    parser.add_argument('bag', type=Path, help='bag folder')
    parser.add_argument('-r', '--rate', type=float, default=1.0, help='speed (default 1)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='play only these topics (e.g. /camera/image_raw '
                             '/raapwaste/detections)')
    parser.add_argument('--remap', nargs='+', default=[], metavar='FROM:=TO',
                        help='publish topic FROM as TO')
    parser.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    parser.add_argument('--clock-rate-hz', type=float, default=100.0)
    parser.add_argument('--start-offset-s', type=float, default=0.0,
                        help='start this far into the bag')
    parser.add_argument('--wait-for-subscribers-s', type=float, default=0.0,
                        help='wait up to this long for a subscriber on every topic first')
    parser.add_argument('--recorded-qos', action='store_true',
                        help='offer exactly the recorded QoS (default: best-effort topics are '
                             'offered reliable, so reliable subscribers miss nothing)')
    parser.add_argument('--info', action='store_true', help='print the bag\'s topics and exit')
    parser.add_argument('--recover', action='store_true',
                        help='close an interrupted recording (no metadata.yaml) or salvage a '
                             'truncated bag, keeping every complete message, and exit')
    return parser


def replay_main(argv: Sequence[str] | None = None) -> int:
    """``raapwaste replay BAG [options] [--ros-args ...]``; returns the exit code."""
    from raapwaste_bags.errors import BagError
    from raapwaste_bags.metadata import topics_summary
    from raapwaste_bags.reader import BagReader, recover_bag

    own, ros = _split_ros_args(argv)
    args = replay_parser().parse_args(own)
    for remap in args.remap:
        if ':=' not in remap:
            print(f'error: --remap {remap!r}: expected FROM:=TO', file=sys.stderr)
            return EXIT_BAD_CONFIG
    try:
        if args.recover:
            recovered = recover_bag(args.bag)
            print(f'{args.bag}: recovered {recovered.message_count} messages on '
                  f'{len(recovered.topics)} topics')
            return EXIT_OK
        with BagReader(args.bag) as reader:
            metadata = reader.metadata
    except BagError as err:
        print(f'error: {err}', file=sys.stderr)
        return EXIT_FAILED
    print(f'{args.bag}: {metadata.message_count} messages, {metadata.duration_ns * 1e-9:.3f} s\n'
          f'{topics_summary(metadata.topics)}')
    if args.info:
        return EXIT_OK
    ros_args = ['raapwaste-replay', '--ros-args', *(a for r in args.remap for a in ('-r', r)),
                *ros]
    overrides = [('bag', str(args.bag)), ('rate', args.rate),
                 ('publish_clock', not args.no_clock), ('clock_rate_hz', args.clock_rate_hz),
                 ('start_offset_s', args.start_offset_s),
                 ('wait_for_subscribers_s', args.wait_for_subscribers_s),
                 ('reliable', not args.recorded_qos)]
    if args.topics:
        overrides.append(('topics', list(args.topics)))
    nodes: list[Any] = []

    def make_node() -> Any:
        from raapwaste_bags.replay_node import ReplayNode

        nodes.append(ReplayNode([_parameter(k, v) for k, v in overrides]))
        nodes[-1].start()
        return nodes[-1]

    return run_node(make_node, ros_args, threads=2)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m raapwaste_bags.cli record|replay ...`` (the same as ``raapwaste record``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    commands = {'record': record_main, 'replay': replay_main}
    if not args or args[0] not in commands:
        print('usage: python -m raapwaste_bags.cli {record,replay} ...', file=sys.stderr)
        return EXIT_BAD_CONFIG
    return commands[args[0]](args[1:])


if __name__ == '__main__':
    sys.exit(main())
