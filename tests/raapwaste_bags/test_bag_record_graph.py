"""``raapwaste record`` in its own process records another process's traffic exactly."""

from __future__ import annotations

import re
import signal
import sys
from pathlib import Path
from typing import Any

import pytest
from rclpy.serialization import deserialize_message

from raapwaste_bags import BagReader
from tests.raapwaste_bags.bag_samples import PER_TOPIC, TOPICS, message_type, samples
from tests.ros_helpers import NodeProcess, wait_for

pytestmark = pytest.mark.graph

DEADLINE_S = 60.0


def recorder(tmp_path: Path, output: Path) -> NodeProcess:
    return NodeProcess(
        [sys.executable, '-m', 'raapwaste_bags.cli', 'record', '-o', str(output), '--wall-time',
         '--topics', *TOPICS, '--ros-args', '-p', 'status_period_s:=0.1'],
        'recorder', tmp_path)


def recorded_count(process: NodeProcess) -> int:
    counts = re.findall(r'recorded (\d+) messages', process.output())
    return int(counts[-1]) if counts else 0


@pytest.fixture
def peer_factory(ros_domain: int, tmp_path: Path) -> Any:
    started: list[NodeProcess] = []

    def start(mode: str) -> NodeProcess:
        started.append(NodeProcess([sys.executable, '-m', 'tests.raapwaste_bags.bag_peer', mode],
                                   f'peer_{mode}', tmp_path))
        return started[-1]

    yield start
    for process in started:
        process.stop()


def test_recorded_messages_equal_the_published_ones(tmp_path: Path, peer_factory: Any) -> None:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    output = tmp_path / 'recorded'
    rec = recorder(tmp_path, output)
    peer = peer_factory('once')
    total = len(TOPICS) * PER_TOPIC
    assert wait_for(lambda: 'ACKED' in peer.output(), DEADLINE_S), peer.output() + rec.output()
    assert wait_for(lambda: recorded_count(rec) >= total, DEADLINE_S), rec.output()
    assert rec.stop() == 0, rec.output()

    sent: dict[str, list[Any]] = {}
    for topic, msg in samples():
        sent.setdefault(topic, []).append(msg)
    with BagReader(output) as reader:
        got: dict[str, list[Any]] = {}
        stamps = []
        for m in reader.messages():
            got.setdefault(m.topic, []).append(
                deserialize_message(m.data, message_type(m.type_name)))
            stamps.append(m.log_time_ns)
        assert reader.metadata.message_count == total
        assert reader.topics['/camera/camera_info'].offered_qos_profiles[0].durability.value == (
            'transient_local')
    assert got == sent
    assert stamps == sorted(stamps) and stamps[0] > 1_600_000_000 * 10 ** 9  # wall time

    typestore = get_typestore(Stores.EMPTY)
    with Reader(output) as bag:
        for connection in bag.connections:
            typestore.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        # The recorded bytes are the received ones: rosbags accepts every message.
        decoded = [typestore.deserialize_cdr(raw, c.msgtype) for c, _, raw in bag.messages()]
    assert len(decoded) == total


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_an_interrupted_recording_has_valid_metadata(tmp_path: Path, peer_factory: Any,
                                                     sig: signal.Signals) -> None:
    import os

    output = tmp_path / 'interrupted'
    rec = recorder(tmp_path, output)
    peer = peer_factory('stream')
    assert wait_for(lambda: recorded_count(rec) > 50, DEADLINE_S), peer.output() + rec.output()
    os.killpg(rec.proc.pid, sig)  # in the middle of the stream
    assert rec.proc.wait(timeout=DEADLINE_S) == 0, rec.output()
    rec.stop()
    with BagReader(output) as reader:
        messages = list(reader.messages())
        metadata = reader.metadata
    assert metadata.message_count == len(messages) > 50
    assert sum(t.message_count for t in metadata.topics) == len(messages)
    assert metadata.starting_time_ns == messages[0].log_time_ns
    assert metadata.starting_time_ns + metadata.duration_ns == messages[-1].log_time_ns


def test_a_recording_with_a_max_duration_ends_by_itself(tmp_path: Path,
                                                        peer_factory: Any) -> None:
    output = tmp_path / 'timed'
    rec = NodeProcess(
        [sys.executable, '-m', 'raapwaste_bags.cli', 'record', '-o', str(output), '--wall-time',
         '--max-duration-s', '0.5', '--topics', *TOPICS], 'recorder', tmp_path)
    peer_factory('stream')
    assert wait_for(lambda: not rec.alive(), DEADLINE_S), rec.output()
    assert rec.stop() == 0, rec.output()
    with BagReader(output) as reader:
        assert reader.metadata.duration_ns >= 0.5e9
        assert reader.metadata.message_count == len(list(reader.messages())) > 0


def test_a_topic_known_from_a_subscription_is_recorded_once_published(
        tmp_path: Path, rclpy_context: Any) -> None:
    """A best-effort camera whose subscriber (perception) came first is still recorded."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import qos_profile_sensor_data

    from raapwaste_bags.record_node import RecorderNode

    image_type = message_type(TOPICS['/camera/image_raw'])
    peer = Node('camera_peer', context=rclpy_context)
    peer.create_subscription(image_type, '/camera/image_raw', lambda _: None,
                             qos_profile_sensor_data)
    rec = RecorderNode([Parameter('output', value=str(tmp_path / 'camera')),
                        Parameter('topics', value=['/camera/image_raw']),
                        Parameter('discovery_period_s', value=0.05)], context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(peer)
    executor.add_node(rec)

    def spin_for(predicate: Any) -> bool:
        return wait_for(lambda: executor.spin_once(timeout_sec=0.02) or predicate(), DEADLINE_S)

    try:
        # The topic is in the graph (a subscription), with no publisher: nothing to match yet.
        assert spin_for(lambda: any(t == '/camera/image_raw'
                                    for t, _ in rec.get_topic_names_and_types()))
        camera = peer.create_publisher(image_type, '/camera/image_raw', qos_profile_sensor_data)

        def published_and_recorded() -> bool:
            camera.publish(samples()[0][1])
            return rec.writer.metadata().message_count > 0

        assert spin_for(published_and_recorded)
    finally:
        metadata = rec.close_bag()
        rec.destroy_node()
        peer.destroy_node()
    assert metadata is not None and metadata.topics[0].offered_qos_profiles[0].reliability.value \
        == 'best_effort'
