"""Sample traffic for the bag tests: fully set messages of the graph's topics, and comparison.

``same_values`` compares an rclpy message with what another decoder made of it (rosbags'
dataclasses, mcap_ros2's dynamic classes) field by field, guided by the rclpy field types.
"""

from __future__ import annotations

import array
import importlib
from typing import Any

from tests.raapwaste_msgs.interfaces import filled

# topic -> message type; the graph's topics plus a plan, which nests the most types.
TOPICS: dict[str, str] = {
    '/camera/image_raw': 'sensor_msgs/msg/Image',
    '/camera/camera_info': 'sensor_msgs/msg/CameraInfo',
    '/raapwaste/detections': 'raapwaste_msgs/msg/DetectedObjectArray',
    '/raapwaste/grasps': 'raapwaste_msgs/msg/GraspCandidateArray',
    '/raapwaste/sim/events': 'raapwaste_msgs/msg/SimEvent',
    '/raapwaste/metrics': 'raapwaste_msgs/msg/SortingMetrics',
    '/raapwaste/plan': 'raapwaste_msgs/msg/ManipulationPlan',
    '/joint_states': 'sensor_msgs/msg/JointState',
}
PER_TOPIC = 3


def message_type(type_name: str) -> Any:
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def sample(topic: str, index: int) -> Any:
    """The ``index``-th message of ``topic``: every field set, different for each index."""
    msg = filled(message_type(TOPICS[topic])(), seed=10 * index + len(topic))
    if TOPICS[topic] == 'sensor_msgs/msg/Image':
        msg.height, msg.width, msg.encoding, msg.step = 6, 8, 'rgb8', 24
        msg.data = bytes((index * 31 + i) % 256 for i in range(6 * 24))
    return msg


def samples() -> list[tuple[str, Any]]:
    """Every topic's messages, interleaved: (topic, message)."""
    return [(topic, sample(topic, i)) for i in range(PER_TOPIC) for topic in TOPICS]


def _plain_rclpy(value: Any, field_type: str) -> Any:
    if field_type.startswith('sequence<') or field_type.endswith(']'):
        inner = (field_type[len('sequence<'):-1].split(',')[0] if field_type.startswith('seq')
                 else field_type.split('[')[0])
        return [_plain_rclpy(v, inner) for v in value]
    if field_type in ('octet', 'byte'):
        return value[0] if isinstance(value, bytes) else int(value)
    if field_type == 'char':
        return ord(value) if isinstance(value, str) else int(value)
    if hasattr(value, 'get_fields_and_field_types'):
        return {k: _plain_rclpy(getattr(value, k), t)
                for k, t in value.get_fields_and_field_types().items()}
    return value.item() if hasattr(value, 'item') else value


def plain(msg: Any) -> dict[str, Any]:
    """An rclpy message as nested dicts and lists of Python scalars."""
    return _plain_rclpy(msg, 'message')


def plain_other(value: Any) -> Any:
    """Another decoder's message as nested dicts and lists of Python scalars."""
    if isinstance(value, (bytes, bytearray, array.array)):
        return list(value)
    if hasattr(value, 'tolist'):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain_other(v) for v in value]
    fields = getattr(value, '__dataclass_fields__', None) or getattr(value, '__slots__', None)
    if fields is not None and not isinstance(value, (str, int, float, bool)):
        # Upper-case names are constants (rosbags keeps them as fields), not data.
        return {k: plain_other(getattr(value, k)) for k in fields
                if not k.startswith('_') and not k.isupper()}
    return value


def same_values(rclpy_msg: Any, other: Any) -> bool:
    """True when ``other`` decodes to the same field values as ``rclpy_msg``."""
    return plain(rclpy_msg) == plain_other(other)
