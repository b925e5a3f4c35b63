"""The playback loop keeps the bag's timeline at a rate, with a clock that never runs back."""

from __future__ import annotations

import pytest

from raapwaste_bags.reader import BagMessage
from raapwaste_bags.timeline import Playback, Timeline

T0_NS = 5_000_000_000


class FakeWall:
    """A wall clock that moves only when the playback waits."""

    def __init__(self, stop_after_s: float = float('inf')) -> None:
        self.t_s = 100.0
        self.stop_at_s = 100.0 + stop_after_s

    def now(self) -> float:
        return self.t_s

    def wait(self, dt_s: float) -> bool:
        self.t_s += dt_s
        return self.t_s >= self.stop_at_s


def messages(offsets_ms: list[int]) -> list[BagMessage]:
    return [BagMessage(f'/t{i % 2}', 'std_msgs/msg/String', T0_NS + ms * 1_000_000, b'')
            for i, ms in enumerate(offsets_ms)]


@pytest.mark.parametrize('rate', [0.5, 1.0, 4.0])
def test_messages_leave_at_their_bag_time_over_the_rate(rate: float) -> None:
    wall = FakeWall()
    sent: list[tuple[float, int]] = []
    result = Playback(messages([0, 10, 10, 250, 1000]), rate, 0.0, wall.now,
                      wall.wait).run(lambda m: sent.append((wall.t_s, m.log_time_ns)),
                                     lambda _: None)
    assert result.messages == 5 and not result.stopped and result.clock_ticks == 0
    for wall_s, stamp in sent:
        assert wall_s == pytest.approx(100.0 + (stamp - T0_NS) * 1e-9 / rate)


def test_the_clock_advances_monotonically_and_ends_at_the_last_message() -> None:
    wall = FakeWall()
    ticks: list[int] = []
    seen: list[tuple[int, int]] = []
    result = Playback(messages([0, 30, 500, 510]), 2.0, 0.01, wall.now, wall.wait).run(
        lambda m: seen.append((m.log_time_ns, ticks[-1])), ticks.append)
    assert ticks == sorted(ticks)
    assert ticks[0] == T0_NS and ticks[-1] == T0_NS + 510_000_000
    assert len(set(ticks)) > 10  # ticking at 100 Hz over 0.255 s of wall time
    assert result.clock_ticks == len(ticks)
    for stamp, clock_before in seen:
        assert clock_before <= stamp  # the clock never runs ahead of a message


def test_a_stop_request_ends_playback_early() -> None:
    wall = FakeWall(stop_after_s=0.2)
    result = Playback(messages([0, 100, 1000, 2000]), 1.0, 0.05, wall.now, wall.wait).run(
        lambda _: None, lambda _: None)
    assert result.stopped and result.messages == 2
    assert result.last_bag_ns == T0_NS + 100_000_000


def test_an_empty_bag_plays_nothing() -> None:
    wall = FakeWall()
    result = Playback([], 1.0, 0.01, wall.now, wall.wait).run(lambda _: None, lambda _: None)
    assert (result.messages, result.clock_ticks, result.last_bag_ns) == (0, 0, None)


@pytest.mark.parametrize('rate', [0.0, -1.0, float('nan')])
def test_a_rate_that_is_not_positive_is_refused(rate: float) -> None:
    with pytest.raises(ValueError, match='rate'):
        Timeline(0, 0.0, rate)
    with pytest.raises(ValueError, match='rate'):
        Playback([], rate, 0.0, lambda: 0.0, lambda _: False)


def test_timeline_maps_both_ways() -> None:
    timeline = Timeline(T0_NS, 10.0, 2.0)
    assert timeline.wall_time_s(T0_NS + 2_000_000_000) == pytest.approx(11.0)
    assert timeline.bag_time_ns(11.0) == T0_NS + 2_000_000_000
