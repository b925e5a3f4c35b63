"""QoS profiles as plain values, in the YAML form rosbag2 (bag format version 9) stores them.

A bag remembers the QoS each topic's publishers offered, so a player can offer the same (a
transient-local ``/camera/camera_info`` stays latched on replay) and a recorder can ask for what
was offered (best effort where any publisher is best effort, as rosbag2 adapts). Version 9 writes
the policies by name (``keep_last``, ``reliable``, ``volatile``, ``automatic``) and durations as
``sec``/``nsec``, infinite as ``9223372036 s 854775807 ns``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any

import yaml

INFINITE_NS = 2 ** 63 - 1
# Fast DDS reports an infinite duration as the largest DDS Duration_t: 0x7fffffff s, 0xffffffff ns.
_DDS_INFINITE_NS = 0x7FFFFFFF * 10 ** 9 + 0xFFFFFFFF


class History(Enum):
    """How many samples a history keeps."""

    SYSTEM_DEFAULT = 'system_default'
    KEEP_LAST = 'keep_last'
    KEEP_ALL = 'keep_all'
    UNKNOWN = 'unknown'


class Reliability(Enum):
    """Whether delivery is retried."""

    SYSTEM_DEFAULT = 'system_default'
    RELIABLE = 'reliable'
    BEST_EFFORT = 'best_effort'
    UNKNOWN = 'unknown'
    BEST_AVAILABLE = 'best_available'


class Durability(Enum):
    """Whether late joiners get the last samples."""

    SYSTEM_DEFAULT = 'system_default'
    TRANSIENT_LOCAL = 'transient_local'
    VOLATILE = 'volatile'
    UNKNOWN = 'unknown'
    BEST_AVAILABLE = 'best_available'


class Liveliness(Enum):
    """Who asserts that a publisher is alive."""

    SYSTEM_DEFAULT = 'system_default'
    AUTOMATIC = 'automatic'
    MANUAL_BY_NODE = 'manual_by_node'
    MANUAL_BY_TOPIC = 'manual_by_topic'
    UNKNOWN = 'unknown'
    BEST_AVAILABLE = 'best_available'


# rmw's numeric values, used by bag versions before 9 (and read for compatibility).
_NUMERIC: dict[type[Enum], list[str]] = {
    History: ['system_default', 'keep_last', 'keep_all', 'unknown'],
    Reliability: ['system_default', 'reliable', 'best_effort', 'unknown', 'best_available'],
    Durability: ['system_default', 'transient_local', 'volatile', 'unknown', 'best_available'],
    Liveliness: ['system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
                 'best_available'],
}


def normalise_duration_ns(duration_ns: int) -> int:
    """0 (rmw's "default") and every DDS rendering of infinity become INFINITE_NS."""
    if duration_ns <= 0 or duration_ns >= min(INFINITE_NS, _DDS_INFINITE_NS):
        return INFINITE_NS
    return duration_ns


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile. Durations in ns; INFINITE_NS means not set."""

    history: History = History.KEEP_LAST
    depth: int = 10
    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: Liveliness = Liveliness.AUTOMATIC
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The rosbag2 v9 mapping of this profile (key order as rosbag2 writes it)."""
        return {
            'history': self.history.value,
            'depth': self.depth,
            'reliability': self.reliability.value,
            'durability': self.durability.value,
            'deadline': _duration_dict(self.deadline_ns),
            'lifespan': _duration_dict(self.lifespan_ns),
            'liveliness': self.liveliness.value,
            'liveliness_lease_duration': _duration_dict(self.liveliness_lease_duration_ns),
            'avoid_ros_namespace_conventions': self.avoid_ros_namespace_conventions,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> QosProfile:
        """Parse a v9 (names) or older (numbers) profile mapping; ValueError when malformed."""
        try:
            return cls(
                history=_policy(History, data['history']),
                depth=int(data['depth']),
                reliability=_policy(Reliability, data['reliability']),
                durability=_policy(Durability, data['durability']),
                deadline_ns=_duration_ns(data['deadline']),
                lifespan_ns=_duration_ns(data['lifespan']),
                liveliness=_policy(Liveliness, data['liveliness']),
                liveliness_lease_duration_ns=_duration_ns(data['liveliness_lease_duration']),
                avoid_ros_namespace_conventions=bool(data['avoid_ros_namespace_conventions']),
            )
        except (KeyError, TypeError, IndexError) as err:
            raise ValueError(f'offered_qos_profiles: malformed profile {data!r}: {err}') from err


def _duration_dict(duration_ns: int) -> dict[str, int]:
    sec, nsec = divmod(normalise_duration_ns(duration_ns), 10 ** 9)
    return {'sec': sec, 'nsec': nsec}


def _duration_ns(data: dict[str, Any]) -> int:
    return normalise_duration_ns(int(data['sec']) * 10 ** 9 + int(data['nsec']))


def _policy(enum: Any, value: Any) -> Any:
    if isinstance(value, int) and not isinstance(value, bool):
        value = _NUMERIC[enum][value]
    try:
        return enum(str(value).lower())
    except ValueError:
        return enum('unknown')


class _IndentedDumper(yaml.SafeDumper):
    """Indents sequences inside mappings, as yaml-cpp (and so rosbag2) writes them."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)


def dump_yaml(data: Any) -> str:
    """Block-style YAML in rosbag2's layout, keys in insertion order."""
    return yaml.dump(data, Dumper=_IndentedDumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True)


def profiles_to_yaml(profiles: Sequence[QosProfile]) -> str:
    """The ``offered_qos_profiles`` string of an MCAP channel's metadata ('' when none)."""
    if not profiles:
        return ''
    return dump_yaml([p.to_dict() for p in profiles]).rstrip('\n')


def profiles_from_yaml(data: str | list[Any] | None) -> list[QosProfile]:
    """Profiles from a channel's YAML string or a metadata.yaml list; ValueError if malformed."""
    if not data:
        return []
    items = yaml.safe_load(data) if isinstance(data, str) else data
    if not isinstance(items, list):
        raise ValueError(f'offered_qos_profiles: expected a list, got {items!r}')
    return [QosProfile.from_dict(item) for item in items]


def adapt_to_offers(offers: Sequence[QosProfile], depth: int) -> QosProfile:
    """The subscription profile that matches every offer and loses the least (rosbag2's rule).

    Reliable only if every publisher is reliable, transient local only if every publisher is;
    with no publishers known, reliable and volatile.
    """
    reliable = all(o.reliability == Reliability.RELIABLE for o in offers)
    latched = bool(offers) and all(o.durability == Durability.TRANSIENT_LOCAL for o in offers)
    return QosProfile(
        history=History.KEEP_LAST, depth=depth,
        reliability=Reliability.RELIABLE if reliable else Reliability.BEST_EFFORT,
        durability=Durability.TRANSIENT_LOCAL if latched else Durability.VOLATILE)
