"""``raapwaste report RUN_DIR|BAG``: redraw a trial's pictures, from its report or a bag.

    raapwaste report runs/20261221-080000/ur5e-spt     # its report.json
    raapwaste report runs/my_bag --robot ur5e          # a rosbag2 folder recorded from a trial

From a report, the pictures are drawn from its ``timeline`` section. From a bag (a folder with
``metadata.yaml``), the timeline is rebuilt from what the metrics node hears: the sim's
ground-truth events (``/raapwaste/sim/events``), the plans the executor began
(``/raapwaste/executor/plan``) and the metrics over time (``/raapwaste/metrics``); the pickable
windows come from ``--robot``'s model. The PNGs go into the folder (``--out`` elsewhere).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from raapwaste_launch.report_plots import draw_report
from raapwaste_launch.trial import GRIPPERS, ROBOTS

EVENTS_TOPIC = '/raapwaste/sim/events'
METRICS_TOPIC = '/raapwaste/metrics'


def report_from_bag(bag: Path, robot: str, gripper: str) -> dict[str, Any]:
    """A report with a ``timeline`` section (and the last metrics) rebuilt from a bag."""
    from rclpy.serialization import deserialize_message

    from raapwaste_bags import BagReader
    from raapwaste_bags.conversions import message_class
    from raapwaste_robots import load_cell
    from raapwaste_robots.loader import load_robot
    from raapwaste_runtime.diagnostic_names import PLAN_TOPIC
    from raapwaste_sim import conversions as conv
    from raapwaste_sim.timeline import TimelineRecorder

    timeline = TimelineRecorder([robot])
    last_metrics: Any = None
    end_s = 0.0
    with BagReader(bag) as reader:
        classes = {name: message_class(info.type_name)
                   for name, info in reader.topics.items()
                   if name in (EVENTS_TOPIC, METRICS_TOPIC, PLAN_TOPIC)}
        if EVENTS_TOPIC not in classes:
            raise ValueError(f'{bag}: no {EVENTS_TOPIC} recorded; the timeline needs the '
                             "sim's events (record them: config/record.yaml)")
        for message in reader.messages(classes):
            msg = deserialize_message(message.data, classes[message.topic])
            if message.topic == EVENTS_TOPIC:
                try:
                    event = conv.sim_event_from_msg(msg)
                except KeyError:
                    continue  # an unknown code: the metrics reject it too
                timeline.add_event(event)
                end_s = max(end_s, event.t_s)
            elif message.topic == PLAN_TOPIC:
                for span in conv.segment_spans_from_plan_msg(msg):
                    timeline.add_segment(robot, span)
            else:
                last_metrics = msg
                end_s = max(end_s, float(msg.elapsed_s))
                timeline.add_sample(float(msg.elapsed_s), float(msg.sorting_throughput_per_min),
                                    float(msg.sorting_ratio_pct))
    document = timeline.document(end_s, load_cell().belt_speed_mps,
                                 {robot: load_robot(robot, gripper)})
    report: dict[str, Any] = {'timeline': document,
                              'trial': {'robot': robot, 'gripper': gripper, 'bag': str(bag)}}
    if last_metrics is not None:
        report['metrics'] = {
            'sorting_throughput_per_min': float(last_metrics.sorting_throughput_per_min),
            'sorting_ratio_pct': float(last_metrics.sorting_ratio_pct),
            'grasping_success_pct': float(last_metrics.grasping_success_pct)}
    return report


def report_main(argv: Sequence[str]) -> int:
    """``raapwaste report``; the exit code (0 drawn, 1 nothing to draw, 2 bad input)."""
    parser = argparse.ArgumentParser(prog='raapwaste report', description=__doc__.split('\n')[0])
    parser.add_argument('source', help='a run folder with report.json, a report.json, or a bag')
    parser.add_argument('--robot', choices=ROBOTS, default='ur5e',
                        help="a bag's robot (for the pickable windows), default ur5e")
    parser.add_argument('--gripper', choices=GRIPPERS, default='vacuum')
    parser.add_argument('--out', default='', help='where the PNGs go (default: the source)')
    args = parser.parse_args(list(argv))
    from raapwaste_bags import BagError

    source = Path(args.source)
    try:
        if (source / 'metadata.yaml').exists():
            report = report_from_bag(source, args.robot, args.gripper)
            folder = source
        else:
            path = source / 'report.json' if source.is_dir() else source
            report = json.loads(path.read_text())
            folder = path.parent
    except (OSError, ValueError, BagError) as err:
        print(f'error: report: {err}', file=sys.stderr)
        return 2
    pictures = draw_report(report, Path(args.out) if args.out else folder)
    if not pictures:
        print(f'error: report: {source} has no timeline (a report written before timelines '
              'were recorded)', file=sys.stderr)
        return 1
    print('\n'.join(str(p) for p in pictures))
    return 0
