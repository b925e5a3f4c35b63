"""Make the small recorded CDW stream the project ships (camera, detections, events, clock).

``generate_stream`` (the shipped ``data/cdw_stream``): runs the launch description
``config/launch/record_stream.yaml`` (the simulator with its camera, perception and the
recorder, one process each; the robot stays idle) until the bag spans ``duration_s`` of sim
time, then checks the bag is whole (``raapwaste_bags.stream``). From a shell::

    python -m raapwaste_launch.cdw_stream data/cdw_stream --duration-s 20

The graph runs with :data:`DDS_PROFILE` (Fast DDS with a shared-memory segment large enough for
a camera frame): with Fast DDS's defaults best-effort frames are lost on the way.

Two lower-level ways:

* ``record_stream``: with a graph already running, record its stream topics for
  ``duration_s`` of sim time, in this process.
* ``write_stream``: from a headless source (the simulated world stepped in-process, no DDS)
  that yields already serialized messages; the bag is then the same for the same seed.

``raapwaste replay`` of the shipped bag with ``--topics /camera/image_raw /camera/camera_info``
feeds perception, with ``--topics /raapwaste/detections`` the grasp generator and scheduler.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any, Protocol

from raapwaste_bags.errors import BagError, BagExistsError
from raapwaste_bags.metadata import BagMetadata
from raapwaste_bags.stream import CDW_STREAM_TOPICS, StreamSummary, check_stream, summarize_stream
from raapwaste_bags.writer import BagWriter
from raapwaste_runtime.node_main import DDS_PROFILE
from raapwaste_runtime.paths import REPO

LAUNCH_DESCRIPTION = REPO / 'config' / 'launch' / 'record_stream.yaml'
SHIPPED_STREAM = REPO / 'data' / 'cdw_stream'
"""The stream the project ships (tests, README); made by ``generate_stream`` with the defaults."""
DDS_PROFILE_VARIABLE = 'FASTRTPS_DEFAULT_PROFILES_FILE'
WALL_MARGIN_S = 30.0

__all__ = ['CDW_STREAM_TOPICS', 'DDS_PROFILE', 'SHIPPED_STREAM', 'StreamSource', 'dds_environment',
           'generate_stream', 'record_stream', 'write_stream']


def dds_environment() -> dict[str, str]:
    """Environment for node processes that carry camera frames (the user's profile wins)."""
    return {DDS_PROFILE_VARIABLE: os.environ.get(DDS_PROFILE_VARIABLE, str(DDS_PROFILE))}


def generate_stream(output: Path, settings: Mapping[str, Any] | None = None,
                    out: IO[str] | None = None, attempts: int = 3) -> StreamSummary:
    """Record the CDW stream to the new bag folder ``output`` by running the graph.

    A recording in which a frame was lost (best-effort camera on a loaded machine) is not whole;
    it is deleted and the graph is run again, up to ``attempts`` times in all.

    Args:
        output: bag folder to create; it must not exist.
        settings: overrides of the launch description's settings (``duration_s``, ``seed``,
            ``placement_rate_per_min``, ``camera_rate_hz``, ``real_time_factor``).
        out: where the nodes' prefixed log lines go (default stdout).
        attempts: recordings tried before giving up (>= 1).

    Raises:
        BagExistsError: ``output`` exists.
        StreamError: the graph did not end cleanly, or no recording was whole.
        LaunchDescriptionError: a setting is unknown.
    """
    from raapwaste_bags.errors import StreamError
    from raapwaste_launch.description import load_description
    from raapwaste_launch.launcher import Launcher, LaunchExit

    if attempts < 1:
        raise ValueError(f'attempts = {attempts}: allowed >= 1')
    output = Path(output).resolve()
    if output.exists():
        raise BagExistsError(f'{output}: exists already; choose another output')
    overrides = {**(settings or {}), 'output': str(output)}
    description = load_description(LAUNCH_DESCRIPTION, overrides)
    sink = out or sys.stdout
    for attempt in range(1, attempts + 1):
        code = Launcher(description, out=out, env=dds_environment()).run()
        if code != LaunchExit.OK:
            raise StreamError(f'{output}: the recording graph ended with exit code {int(code)}')
        try:
            return check_stream(summarize_stream(output))
        except StreamError as err:
            if attempt == attempts:
                raise
            print(f'attempt {attempt} of {attempts}: {err}; recording again', file=sink)
            shutil.rmtree(output)  # made by this call a moment ago, and not whole
    raise AssertionError('unreachable')  # the loop returns or raises


class StreamSource(Protocol):
    """A headless producer of a CDW stream (e.g. the simulator stepped without DDS)."""

    def topics(self) -> Mapping[str, str]:
        """Topic name -> message type (``pkg/msg/Type``)."""
        ...

    def messages(self, duration_s: float) -> Iterator[tuple[int, str, bytes]]:
        """``(stamp_ns, topic, cdr_bytes)`` in time order, for ``duration_s`` of sim time."""
        ...


def write_stream(path: Path, source: StreamSource, duration_s: float) -> BagMetadata:
    """Write ``duration_s`` of ``source`` to the bag folder ``path``; returns its metadata."""
    if not duration_s > 0.0:
        raise ValueError(f'duration_s = {duration_s}: allowed > 0')
    with BagWriter(path) as bag:
        for topic, type_name in source.topics().items():
            bag.add_topic(topic, type_name)
        for stamp_ns, topic, data in source.messages(duration_s):
            bag.write(topic, stamp_ns, data)
        metadata = bag.metadata()
    return metadata


def record_stream(path: Path, duration_s: float, topics: Sequence[str] = CDW_STREAM_TOPICS,
                  use_sim_time: bool = True) -> BagMetadata:
    """Record ``topics`` of the running graph until the bag spans ``duration_s``.

    Gives up (and still closes the bag) ``duration_s + 30 s`` of wall time after the start.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from raapwaste_bags.record_node import RecorderNode

    if not duration_s > 0.0:
        raise ValueError(f'duration_s = {duration_s}: allowed > 0')
    context = rclpy.Context()
    rclpy.init(context=context)
    node: Any = None
    try:
        node = RecorderNode([Parameter('output', value=str(path)),
                             Parameter('topics', value=list(topics)),
                             Parameter('use_sim_time', value=use_sim_time)], context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + duration_s + WALL_MARGIN_S
        while (time.monotonic() < deadline
               and node.writer.metadata().duration_ns < duration_s * 1e9):
            executor.spin_once(timeout_sec=0.1)
    finally:
        metadata = node.close_bag() if node is not None else None
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    if metadata is None:
        raise RuntimeError(f'{path}: the recorder did not start')
    return metadata


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m raapwaste_launch.cdw_stream OUTPUT [--duration-s 20] ...``; the exit
    code."""
    parser = argparse.ArgumentParser(description=(__doc__ or '').split('\n', 1)[0])
    parser.add_argument('output', type=Path, help='bag folder to create (must not exist)')
    parser.add_argument('--duration-s', type=float, help='span of the bag, sim s (default 20)')
    parser.add_argument('--seed', type=int, help='the sim\'s seed (default 7)')
    parser.add_argument('--placement-rate-per-min', type=float, help='objects/min (default 30)')
    parser.add_argument('--camera-rate-hz', type=float, help='frames per sim s (default 3)')
    parser.add_argument('--check', action='store_true',
                        help='only describe and check an existing stream')
    args = parser.parse_args(argv)
    try:
        if args.check:
            summary = check_stream(summarize_stream(args.output))
        else:
            names = ('duration_s', 'seed', 'placement_rate_per_min', 'camera_rate_hz')
            settings = {n: getattr(args, n) for n in names if getattr(args, n) is not None}
            summary = generate_stream(args.output, settings)
    except (BagError, ValueError) as err:
        print(f'error: {err}', file=sys.stderr)
        return 1
    print('\n'.join(summary.lines()))
    return 0


if __name__ == '__main__':
    sys.exit(main())
