"""What a recorded CDW stream holds, and whether it is whole (no rclpy: decoded with rosbags).

A CDW stream is a bag of the simulator's camera (``/camera/image_raw``, ``/camera/camera_info``),
the perception node's ``/raapwaste/detections``, the sim's ``/raapwaste/sim/events`` and
``/clock``. It is *whole* when perception's output can be reproduced from the bag's frames:
perception publishes one detections message per frame it processed, stamped with the frame's
stamp, so every detections message must have its frame in the bag, and every frame between
the first and the last detections message must have its detections message. A frame lost on
the way to the recorder or to perception breaks that, and so would a replay of the bag.

Decoding uses only the message definitions stored in the bag (rosbags' ``AnyReader``): the
check runs without ROS and shows the bag is self-describing.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from raapwaste_bags.errors import StreamError

IMAGE_TOPIC = '/camera/image_raw'
CAMERA_INFO_TOPIC = '/camera/camera_info'
DETECTIONS_TOPIC = '/raapwaste/detections'
EVENTS_TOPIC = '/raapwaste/sim/events'
CLOCK_TOPIC = '/clock'
CDW_STREAM_TOPICS = (IMAGE_TOPIC, CAMERA_INFO_TOPIC, DETECTIONS_TOPIC, EVENTS_TOPIC, CLOCK_TOPIC)
SPAWNED = 0  # raapwaste_msgs/SimEvent.event of a new object on the belt


@dataclass(frozen=True)
class StreamObject:
    """One object perception reported: its track id, material, centroid and frame stamp."""

    object_id: int
    material: str
    centroid_m: tuple[float, float]
    stamp_ns: int


@dataclass(frozen=True)
class StreamSummary:
    """A CDW stream's content (``summarize_stream``).

    Attributes:
        path: The bag folder.
        size_bytes: Bytes on disk (``metadata.yaml`` and the ``.mcap``).
        duration_s: Span of the bag's log times.
        counts: Messages per topic.
        image_size_px: ``(width, height)`` of the frames; ``(0, 0)`` without frames.
        objects: Every object perception reported, in order.
        spawned: Objects the sim put on the belt (spawn events).
        frame_stamps_ns: Header stamps of the frames.
        detection_stamps_ns: Header stamps of the detections messages.
    """

    path: Path
    size_bytes: int
    duration_s: float
    counts: Mapping[str, int]
    image_size_px: tuple[int, int]
    objects: tuple[StreamObject, ...]
    spawned: int
    frame_stamps_ns: tuple[int, ...]
    detection_stamps_ns: tuple[int, ...]

    def materials(self) -> Counter[str]:
        return Counter(o.material for o in self.objects)

    def lines(self) -> list[str]:
        """A readable description (the data README's numbers)."""
        width, height = self.image_size_px
        by_material = ', '.join(f'{n} {m}' for m, n in sorted(self.materials().items()))
        out = [f'{self.path}: {self.size_bytes / 1e6:.2f} MB, {self.duration_s:.2f} s of sim '
               f'time, {sum(self.counts.values())} messages',
               f'  frames {width}x{height}, {len(self.frame_stamps_ns)}; objects spawned '
               f'{self.spawned}, reported by perception {len(self.objects)} ({by_material})']
        out += [f'  {topic:<24} {n:>6}' for topic, n in sorted(self.counts.items())]
        return out


def stamp_ns(stamp: Any) -> int:
    """A builtin_interfaces/Time (any decoder's) in ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def bag_size_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.iterdir() if f.is_file())


def summarize_stream(path: Path | str) -> StreamSummary:
    """Read a CDW stream bag and describe it.

    Raises:
        StreamError: the folder is not a readable rosbag2 bag.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.interfaces import Connection

    folder = Path(path)
    counts: Counter[str] = Counter()
    frames: list[int] = []
    detections: list[int] = []
    objects: list[StreamObject] = []
    size = (0, 0)
    spawned = 0
    decoded = {IMAGE_TOPIC, DETECTIONS_TOPIC, EVENTS_TOPIC}
    try:
        with AnyReader([folder]) as reader:
            start, end = reader.start_time, reader.end_time
            wanted: list[Connection] = [c for c in reader.connections if c.topic in decoded]
            for connection in reader.connections:
                counts[connection.topic] += connection.msgcount
            for connection, _, raw in reader.messages(connections=wanted):
                msg = reader.deserialize(raw, connection.msgtype)
                if connection.topic == IMAGE_TOPIC:
                    frames.append(stamp_ns(msg.header.stamp))
                    size = (int(msg.width), int(msg.height))
                elif connection.topic == DETECTIONS_TOPIC:
                    t_ns = stamp_ns(msg.header.stamp)
                    detections.append(t_ns)
                    objects += [StreamObject(int(o.id), str(o.material),
                                             (float(o.centroid.x), float(o.centroid.y)), t_ns)
                                for o in msg.objects]
                else:
                    spawned += int(msg.event) == SPAWNED
    except Exception as err:  # noqa: BLE001 - rosbags raises many kinds; one line for the user
        raise StreamError(f'{folder}: cannot read the stream: {err}') from err
    return StreamSummary(folder, bag_size_bytes(folder), max(0, end - start) * 1e-9,
                         dict(counts), size, tuple(objects), spawned, tuple(frames),
                         tuple(detections))


def stream_problems(summary: StreamSummary) -> list[str]:
    """Why the stream is not whole (empty list: it is); see the module docstring."""
    problems = [f'no {t} messages' for t in CDW_STREAM_TOPICS if not summary.counts.get(t)]
    frames = set(summary.frame_stamps_ns)
    detected = set(summary.detection_stamps_ns)
    orphans = sorted(detected - frames)
    if orphans:
        problems.append(f'{len(orphans)} detections messages have no frame in the bag (frames '
                        f'lost by the recorder), first at {orphans[0] * 1e-9:.3f} s')
    if detected:
        # Frames after the last detections message may have been answered after the bag closed.
        first, last = min(detected), max(detected)
        unanswered = sorted(t for t in frames - detected if first <= t <= last)
        if unanswered:
            problems.append(f'{len(unanswered)} frames between {first * 1e-9:.3f} s and '
                            f'{last * 1e-9:.3f} s have no detections (frames lost by '
                            f'perception), first at {unanswered[0] * 1e-9:.3f} s')
    if not summary.objects:
        problems.append('perception reported no object')
    return problems


def check_stream(summary: StreamSummary) -> StreamSummary:
    """``summary`` if the stream is whole, else StreamError listing why."""
    problems = stream_problems(summary)
    if problems:
        raise StreamError(f'{summary.path}: not a whole CDW stream: ' + '; '.join(problems))
    return summary
