"""Seconds <-> ``builtin_interfaces`` Time and Duration: the one conversion of the graph.

Times are rounded to the nearest nanosecond, so a stamp made from ``t_s`` reads back as
``t_s`` to 1 ns: a truncated stamp could put a timed command 1 ns before its time.
"""

from __future__ import annotations

from builtin_interfaces.msg import Duration, Time

_NS_PER_S = 1_000_000_000


def time_to_s(stamp: Time | Duration) -> float:
    """Seconds of a ``builtin_interfaces`` Time or Duration."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _split_ns(t_s: float) -> tuple[int, int]:
    ns = int(round(t_s * 1e9))
    return ns // _NS_PER_S, ns % _NS_PER_S


def s_to_time(t_s: float) -> Time:
    """``builtin_interfaces/Time`` of ``t_s`` seconds (nearest nanosecond)."""
    sec, nanosec = _split_ns(t_s)
    return Time(sec=sec, nanosec=nanosec)


def s_to_duration(t_s: float) -> Duration:
    """``builtin_interfaces/Duration`` of ``t_s`` seconds (nearest nanosecond)."""
    sec, nanosec = _split_ns(t_s)
    return Duration(sec=sec, nanosec=nanosec)
