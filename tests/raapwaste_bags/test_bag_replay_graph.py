"""``raapwaste replay`` plays a bag into the graph: same messages, in order, on bag time."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import pytest
from rclpy.serialization import serialize_message

from raapwaste_bags import BagWriter, QosProfile
from raapwaste_bags.qos import Durability
from tests.raapwaste_bags.bag_samples import TOPICS, message_type, samples
from tests.ros_helpers import NodeProcess

pytestmark = pytest.mark.graph

DEADLINE_S = 60.0
T0_NS = 1_000 * 10 ** 9  # a sim clock, 1000 s after its start
STEP_NS = 20_000_000


def write_bag(path: Path) -> dict[str, list[Any]]:
    sent: dict[str, list[Any]] = {}
    with BagWriter(path) as bag:
        for topic, type_name in TOPICS.items():
            latched = topic == '/camera/camera_info'
            bag.add_topic(topic, type_name, [QosProfile(
                depth=10, durability=Durability.TRANSIENT_LOCAL if latched
                else Durability.VOLATILE)])
        for i, (topic, msg) in enumerate(samples()):
            bag.write(topic, T0_NS + i * STEP_NS, serialize_message(msg))
            sent.setdefault(topic, []).append(msg)
    return sent


def listen(node: Any, topics: dict[str, str]) -> tuple[dict[str, list[Any]], list[int]]:
    """Subscribe ``topics`` (name -> type) and /clock; returns the lists they fill."""
    from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    got: dict[str, list[Any]] = {}
    clock: list[int] = []
    for topic, type_name in topics.items():
        qos = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE,
                         durability=QoSDurabilityPolicy.TRANSIENT_LOCAL
                         if topic == '/camera/camera_info' else QoSDurabilityPolicy.VOLATILE)
        node.create_subscription(message_type(type_name), topic,
                                 lambda m, t=topic: got.setdefault(t, []).append(m), qos)
    node.create_subscription(
        Clock, '/clock', lambda m: clock.append(m.clock.sec * 10 ** 9 + m.clock.nanosec), 100)
    return got, clock


def spin_until_exit(node: Any, process: NodeProcess) -> int:
    import rclpy

    deadline = time.monotonic() + DEADLINE_S
    while process.alive() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.02)
    for _ in range(20):  # take what is still queued
        rclpy.spin_once(node, timeout_sec=0.01)
    assert not process.alive(), process.output()
    return int(process.proc.returncode)


@pytest.fixture
def node(rclpy_context: Any) -> Any:
    from rclpy.node import Node

    listener = Node('replay_listener', context=rclpy_context)
    yield listener
    listener.destroy_node()


def replay(tmp_path: Path, bag: Path, *args: str) -> NodeProcess:
    return NodeProcess([sys.executable, '-m', 'raapwaste_bags.cli', 'replay', str(bag),
                        '--wait-for-subscribers-s', '30', *args], 'replay', tmp_path)


def test_replay_gives_every_message_in_order_on_bag_time(tmp_path: Path, node: Any) -> None:
    sent = write_bag(tmp_path / 'bag')
    got, clock = listen(node, TOPICS)
    process = replay(tmp_path, tmp_path / 'bag', '--rate', '2')
    assert spin_until_exit(node, process) == 0, process.output()
    assert got == sent, process.output()
    assert clock == sorted(clock) and len(set(clock)) > 5  # /clock advanced
    assert T0_NS <= clock[0] and clock[-1] == T0_NS + (len(samples()) - 1) * STEP_NS


def test_replay_plays_only_the_chosen_topics_under_their_new_names(tmp_path: Path,
                                                                   node: Any) -> None:
    sent = write_bag(tmp_path / 'bag')
    wanted = {'/camera/image_raw': TOPICS['/camera/image_raw'],
              '/replayed/detections': TOPICS['/raapwaste/detections']}
    got, _ = listen(node, wanted)
    process = replay(tmp_path, tmp_path / 'bag', '--rate', '4', '--topics',
                     '/camera/image_raw', '/raapwaste/detections',
                     '--remap', '/raapwaste/detections:=/replayed/detections')
    assert spin_until_exit(node, process) == 0, process.output()
    assert got == {'/camera/image_raw': sent['/camera/image_raw'],
                   '/replayed/detections': sent['/raapwaste/detections']}


def test_replay_of_a_missing_bag_fails_with_one_line(tmp_path: Path) -> None:
    from raapwaste_bags.cli import replay_main

    assert replay_main([str(tmp_path / 'nothing')]) == 1
