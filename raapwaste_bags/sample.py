"""Make the small recorded CDW stream the project ships (camera, detections, events, clock).

Two ways, for when the simulator is ready:

* ``record_stream``: with the simulator graph running (``raapwaste launch``), record its
  stream topics for ``duration_s`` of sim time, in this process. From a shell::

      python -m raapwaste_bags.sample data/cdw_stream --duration-s 30

* ``write_stream``: from a headless source (the simulated world stepped in-process, no DDS)
  that yields already serialized messages; the bag is then the same for the same seed.

``replay`` of the shipped bag with ``--topics /camera/image_raw`` feeds perception, with
``--topics /raapwaste/detections`` the scheduler alone.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from raapwaste_bags.metadata import BagMetadata
from raapwaste_bags.writer import BagWriter

CDW_STREAM_TOPICS = ('/camera/image_raw', '/camera/camera_info', '/raapwaste/detections',
                     '/raapwaste/sim/events', '/clock')
WALL_MARGIN_S = 30.0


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
    parser = argparse.ArgumentParser(description=__doc__.split('\n', 1)[0])
    parser.add_argument('output', type=Path)
    parser.add_argument('--duration-s', type=float, default=30.0)
    args = parser.parse_args(argv)
    metadata = record_stream(args.output, args.duration_s)
    print(f'{args.output}: {metadata.message_count} messages, '
          f'{metadata.duration_ns * 1e-9:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
