"""The helpers that make the shipped CDW stream write readable bags."""

from __future__ import annotations

import sys
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message

from raapwaste_bags import BagReader
from raapwaste_launch.cdw_stream import record_stream, write_stream
from tests.raapwaste_bags.bag_samples import TOPICS, sample
from tests.ros_helpers import NodeProcess


class FakeSim:
    """A headless source: one detection array every 100 ms of sim time."""

    def topics(self) -> Mapping[str, str]:
        return {'/raapwaste/detections': TOPICS['/raapwaste/detections']}

    def messages(self, duration_s: float) -> Iterator[tuple[int, str, bytes]]:
        for i in range(int(duration_s * 10)):
            yield i * 100_000_000, '/raapwaste/detections', serialize_message(
                sample('/raapwaste/detections', i))


def test_a_headless_stream_is_written_as_a_bag(tmp_path: Path) -> None:
    metadata = write_stream(tmp_path / 'stream', FakeSim(), duration_s=2.0)
    assert metadata.message_count == 20
    with BagReader(tmp_path / 'stream') as reader:
        assert [m.log_time_ns for m in reader.messages()] == [i * 100_000_000 for i in range(20)]


@pytest.mark.graph
def test_a_running_graph_is_recorded_for_a_duration(ros_domain: int, tmp_path: Path) -> None:
    peer = NodeProcess([sys.executable, '-m', 'tests.raapwaste_bags.bag_peer', 'stream'],
                       'peer', tmp_path)
    try:
        metadata = record_stream(tmp_path / 'live', 0.5, topics=list(TOPICS),
                                 use_sim_time=False)
    finally:
        peer.stop()
    assert metadata.duration_ns >= 0.5e9 and metadata.message_count > 0, peer.output()
    with BagReader(tmp_path / 'live') as reader:
        assert reader.metadata.message_count == metadata.message_count
