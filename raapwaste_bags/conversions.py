"""Between rclpy and raapwaste_bags' plain values: QoS profiles, message classes, /clock."""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import (
    QoSDurabilityPolicy,
    QoSHistoryPolicy,
    QoSLivelinessPolicy,
    QoSReliabilityPolicy,
)
from rclpy.qos import QoSProfile as RclpyQoS
from rosgraph_msgs.msg import Clock

from raapwaste_bags.errors import MessageDefinitionError
from raapwaste_bags.msgdef import MessageType
from raapwaste_bags.qos import (
    INFINITE_NS,
    Durability,
    History,
    Liveliness,
    QosProfile,
    Reliability,
    normalise_duration_ns,
)


def _enum_by_name(enum: Any, name: str, fallback: Any) -> Any:
    return getattr(enum, name.upper(), fallback)


def qos_from_rclpy(profile: RclpyQoS) -> QosProfile:
    """An rclpy profile (e.g. a publisher's offered QoS from the graph) as a plain profile."""
    return QosProfile(
        history=_enum_by_name(History, profile.history.name, History.UNKNOWN),
        depth=int(profile.depth),
        reliability=_enum_by_name(Reliability, profile.reliability.name, Reliability.UNKNOWN),
        durability=_enum_by_name(Durability, profile.durability.name, Durability.UNKNOWN),
        deadline_ns=normalise_duration_ns(profile.deadline.nanoseconds),
        lifespan_ns=normalise_duration_ns(profile.lifespan.nanoseconds),
        liveliness=_enum_by_name(Liveliness, profile.liveliness.name, Liveliness.UNKNOWN),
        liveliness_lease_duration_ns=normalise_duration_ns(
            profile.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def _duration(duration_ns: int) -> Duration:
    # rmw's "default" (0) is how rclpy says "infinite" when a profile is created.
    return Duration(nanoseconds=0 if duration_ns >= INFINITE_NS else duration_ns)


def qos_to_rclpy(profile: QosProfile) -> RclpyQoS:
    """A plain profile as an rclpy profile; unknown policies become the system default."""
    history = _enum_by_name(QoSHistoryPolicy, profile.history.name, QoSHistoryPolicy.KEEP_LAST)
    if history == QoSHistoryPolicy.UNKNOWN:
        history = QoSHistoryPolicy.KEEP_LAST
    return RclpyQoS(
        history=history, depth=max(1, profile.depth),
        reliability=_enum_by_name(QoSReliabilityPolicy, profile.reliability.name,
                                  QoSReliabilityPolicy.SYSTEM_DEFAULT),
        durability=_enum_by_name(QoSDurabilityPolicy, profile.durability.name,
                                 QoSDurabilityPolicy.SYSTEM_DEFAULT),
        deadline=_duration(profile.deadline_ns), lifespan=_duration(profile.lifespan_ns),
        liveliness=_enum_by_name(QoSLivelinessPolicy, profile.liveliness.name,
                                 QoSLivelinessPolicy.SYSTEM_DEFAULT),
        liveliness_lease_duration=_duration(profile.liveliness_lease_duration_ns),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


def message_class(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type``; MessageDefinitionError if it is not installed."""
    msg_type = MessageType.parse(type_name)
    try:
        return getattr(importlib.import_module(f'{msg_type.package}.msg'), msg_type.name)
    except (ImportError, AttributeError) as err:
        raise MessageDefinitionError(f'{msg_type}: Python message class not importable: '
                                     f'{err}') from err


def clock_message(stamp_ns: int) -> Clock:
    """A rosgraph_msgs/Clock at ``stamp_ns``."""
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(stamp_ns, 10 ** 9)
    return msg
