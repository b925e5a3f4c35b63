"""The replay clock: bag time against wall time at a rate, and the playback loop (no rclpy).

``Playback.run`` walks log-time-ordered messages and calls ``on_message`` for each when its
time comes on the wall clock (scaled by ``rate``) and ``on_clock`` with the current bag time
every ``clock_period_s``: the ``/clock`` the rest of the graph runs on. The wall clock and the
wait are injected, so the loop is tested without sleeping; ``wait`` returns True to stop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from raapwaste_bags.reader import BagMessage


@dataclass(frozen=True)
class Timeline:
    """Maps bag time (ns) to wall time (s, monotonic) and back: wall = start + Δbag / rate."""

    bag_start_ns: int
    wall_start_s: float
    rate: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise ValueError(f'rate = {self.rate}: allowed > 0')

    def wall_time_s(self, bag_ns: int) -> float:
        return self.wall_start_s + (bag_ns - self.bag_start_ns) * 1e-9 / self.rate

    def bag_time_ns(self, wall_s: float) -> int:
        return self.bag_start_ns + round((wall_s - self.wall_start_s) * self.rate * 1e9)


@dataclass(frozen=True)
class PlaybackResult:
    """What a playback did: messages and clock ticks published, and whether it was stopped."""

    messages: int
    clock_ticks: int
    stopped: bool
    last_bag_ns: int | None


class Playback:
    """Plays messages on their own timeline.

    Args:
        messages: log-time-ordered messages (``BagReader.messages()``).
        rate: playback speed (2.0 = twice as fast as recorded).
        clock_period_s: wall seconds between two ``on_clock`` calls; 0 = no clock.
        now: monotonic wall clock, s.
        wait: sleep up to the given seconds; returns True to stop playback.
        start_ns: bag time of the start (default: the first message's).
    """

    def __init__(self, messages: Iterable[BagMessage], rate: float, clock_period_s: float,
                 now: Callable[[], float], wait: Callable[[float], bool],
                 start_ns: int | None = None) -> None:
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f'rate = {rate}: allowed > 0')
        if not (math.isfinite(clock_period_s) and clock_period_s >= 0.0):
            raise ValueError(f'clock_period_s = {clock_period_s}: allowed >= 0')
        self._messages = messages
        self._rate = rate
        self._period_s = clock_period_s
        self._now = now
        self._wait = wait
        self._start_ns = start_ns

    def run(self, on_message: Callable[[BagMessage], None],
            on_clock: Callable[[int], None]) -> PlaybackResult:
        """Play to the end or until ``wait`` says stop; returns the counts."""
        iterator = iter(self._messages)
        pending = next(iterator, None)
        if pending is None:
            return PlaybackResult(0, 0, False, None)
        start_ns = pending.log_time_ns if self._start_ns is None else self._start_ns
        timeline = Timeline(start_ns, self._now(), self._rate)
        sent = ticks = 0
        last_ns: int | None = None
        clock_ns = start_ns
        clocked = self._period_s > 0.0
        next_tick = timeline.wall_start_s
        while True:
            wall = self._now()
            if clocked and wall >= next_tick:
                # Bag time never runs backwards, and never ahead of the next message.
                limit = pending.log_time_ns if pending is not None else clock_ns
                clock_ns = max(clock_ns, min(timeline.bag_time_ns(wall), limit))
                on_clock(clock_ns)
                ticks += 1
                next_tick = max(next_tick + self._period_s, wall)
            while pending is not None and timeline.wall_time_s(pending.log_time_ns) <= wall:
                if clocked and pending.log_time_ns > clock_ns:
                    clock_ns = pending.log_time_ns
                on_message(pending)
                sent += 1
                last_ns = pending.log_time_ns
                pending = next(iterator, None)
            if pending is None:
                if clocked:
                    on_clock(max(clock_ns, last_ns or clock_ns))
                    ticks += 1
                return PlaybackResult(sent, ticks, False, last_ns)
            wake = timeline.wall_time_s(pending.log_time_ns)
            if clocked:
                wake = min(wake, next_tick)
            if self._wait(max(0.0, wake - self._now())):
                return PlaybackResult(sent, ticks, True, last_ns)
