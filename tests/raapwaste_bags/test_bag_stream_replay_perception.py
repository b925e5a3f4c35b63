"""Replay of the shipped stream's camera into a live perception node reproduces its detections.

Two processes on the test's private domain: ``raapwaste-perception`` (the project's parameter
files, sim time) and ``raapwaste replay`` of ``/camera/image_raw`` and ``/camera/camera_info``
with ``/clock`` from the bag. Perception's tracker is deterministic for the same frames, so the
objects come back with the recorded ids, materials and stamps, centroids within a millimetre.
Perception subscribes the camera reliable (the replay offers it reliable): on this shared machine
a node stalled for a second or two would otherwise lose the frames sent meanwhile (best effort),
and its ids and stamps would differ from the trial's.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from raapwaste_bags.stream import (
    CAMERA_INFO_TOPIC,
    DETECTIONS_TOPIC,
    IMAGE_TOPIC,
    StreamObject,
    stamp_ns,
    summarize_stream,
)
from raapwaste_launch.cdw_stream import SHIPPED_STREAM, dds_environment
from tests.ros_helpers import REPO, NodeProcess, venv_bin

pytestmark = [pytest.mark.graph, pytest.mark.slow]

DEADLINE_S = 120.0  # wall time for the whole replay (the bag spans 20 s)
CENTROID_TOLERANCE_M = 0.001


@pytest.fixture
def listener(monkeypatch: pytest.MonkeyPatch, ros_domain: int) -> Any:
    """A node on the private domain, with the processes' DDS profile, and what it heard."""
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy

    from raapwaste_msgs.msg import DetectedObjectArray

    for key, value in dds_environment().items():
        monkeypatch.setenv(key, value)
    rclpy.init()
    node = Node('stream_listener')
    heard: list[Any] = []
    subscription = node.create_subscription(
        DetectedObjectArray, DETECTIONS_TOPIC, heard.append,
        QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE))
    try:
        yield node, subscription, heard
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def spin_until(node: Any, predicate: Any, timeout_s: float) -> bool:
    import rclpy

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not predicate():
        rclpy.spin_once(node, timeout_sec=0.05)
    return bool(predicate())


def heard_objects(heard: list[Any]) -> list[StreamObject]:
    return [StreamObject(int(o.id), str(o.material), (o.centroid.x, o.centroid.y),
                         stamp_ns(m.header.stamp)) for m in heard for o in m.objects]


def test_replayed_camera_gives_the_recorded_detections(listener: Any, tmp_path: Path) -> None:
    node, subscription, heard = listener
    recorded = summarize_stream(SHIPPED_STREAM)
    env = dds_environment()
    # a later parameter file wins (a -p value would not beat perception.yaml's); the queue
    # holds every frame of the stream, so a node slowed by a loaded machine drops none
    reliable = tmp_path / 'reliable_camera.yaml'
    reliable.write_text('raapwaste_perception:\n  ros__parameters:\n    camera.reliable: true\n'
                        f'    camera.queue_depth: {len(recorded.frame_stamps_ns) + 10}\n')
    perception = NodeProcess(
        [venv_bin('raapwaste-perception'), '--ros-args',
         '--params-file', str(REPO / 'config' / 'common.yaml'),
         '--params-file', str(REPO / 'config' / 'perception.yaml'),
         '--params-file', str(reliable)],
        'perception', tmp_path, env)
    replay = None
    try:
        assert spin_until(node, lambda: subscription.get_publisher_count() > 0, 60.0), (
            perception.output())
        replay = NodeProcess(
            [sys.executable, '-m', 'raapwaste_bags.cli', 'replay', str(SHIPPED_STREAM),
             '--topics', IMAGE_TOPIC, CAMERA_INFO_TOPIC, '--wait-for-subscribers-s', '30'],
            'replay', tmp_path, env)
        assert spin_until(node, lambda: not replay.alive(), DEADLINE_S), replay.output()
        assert replay.proc.returncode == 0, replay.output()
        # Perception answers every frame; the last answers may still be on their way (on a
        # loaded machine, a queue of them).
        frames = set(recorded.frame_stamps_ns)
        answered = lambda: frames <= {stamp_ns(m.header.stamp) for m in heard}  # noqa: E731
        spin_until(node, answered, 60.0)
        assert answered(), (f'{len(frames - {stamp_ns(m.header.stamp) for m in heard})} of '
                            f'{len(frames)} frames unanswered\n{perception.output()}')
    finally:
        if replay is not None:
            replay.stop()
        perception.stop()
    got = heard_objects(heard)
    # The same objects, materials and stamps; the tracker's ids up to a one-to-one renaming
    # (the recording's perception came up a few frames into the stream, the replay's before it,
    # so its tracker had counted the first frames' candidates already).
    assert [(o.material, o.stamp_ns) for o in got] == [
        (o.material, o.stamp_ns) for o in recorded.objects]
    renaming = {mine.object_id: theirs.object_id for mine, theirs in zip(got, recorded.objects)}
    assert len(set(renaming.values())) == len(renaming)
    assert [renaming[o.object_id] for o in got] == [o.object_id for o in recorded.objects]
    for mine, theirs in zip(got, recorded.objects, strict=True):
        assert math.dist(mine.centroid_m, theirs.centroid_m) <= CENTROID_TOLERANCE_M, (
            mine, theirs)
