"""The claiming protocol as a pure library: claims, races, ties, lapses, lost and late messages."""

from __future__ import annotations

import heapq
import math
import random
from dataclasses import dataclass, field

import pytest

from raapwaste_line.claims import Announcement, Claim, ClaimBook, ClaimRefusal

LAPSE_S = 1.0


def book(robot_id: int, **kwargs: float) -> ClaimBook:
    return ClaimBook(robot_id, LAPSE_S, started_s=-LAPSE_S, **kwargs)  # done listening at 0


def exchange(*books: ClaimBook, now_s: float) -> None:
    """Every book announces once, and every other book hears it at once."""
    announcements = [b.announcement(now_s) for b in books]
    for listener in books:
        for a in announcements:
            listener.hear(a, now_s)


def test_a_free_piece_is_claimed_and_a_held_one_refused_unless_picked_sooner() -> None:
    one, two = book(1), book(2)
    assert isinstance(one.claim(7, pick_t_s=3.0, now_s=0.0), Claim)
    exchange(one, two, now_s=0.0)
    assert two.held_by_others(7, now_s=0.1)
    assert two.pick_before(0.1) == {7: 3.0} and two.committed_by_others(0.1) == frozenset()
    assert two.claim(7, pick_t_s=3.5, now_s=0.1) is ClaimRefusal.HELD
    assert two.claim(7, pick_t_s=3.0, now_s=0.1) is ClaimRefusal.HELD  # a tie: the lower id
    assert two.counts.refused == 2
    assert two.holder(7, now_s=0.1) == one.own_claims[0]
    taken = two.claim(7, pick_t_s=2.0, now_s=0.1)  # sooner: it takes the piece over
    assert isinstance(taken, Claim) and two.counts.taken_over == 1
    assert one.hear(two.announcement(0.1), 0.11).lost == (7,)
    assert not one.holds(7) and one.holder(7, 0.11) == taken


def test_a_committed_claim_stands_against_an_earlier_pick() -> None:
    one, two = book(1), book(2)
    one.claim(7, pick_t_s=3.0, now_s=0.0)
    assert one.commit(7) and not one.commit(7) and not one.commit(8)
    assert one.own_claims[0].committed
    exchange(one, two, now_s=0.0)
    assert two.committed_by_others(0.1) == {7} and two.pick_before(0.1) == {}
    assert two.claim(7, pick_t_s=1.0, now_s=0.1) is ClaimRefusal.HELD
    # a new plan for the piece keeps the commitment
    again = one.claim(7, pick_t_s=3.2, now_s=0.2)
    assert isinstance(again, Claim) and again.committed


@pytest.mark.parametrize('one_first', [True, False])
def test_a_race_against_a_committed_claim_is_won_by_it(one_first: bool) -> None:
    one, two = book(1), book(2)
    one.claim(5, pick_t_s=4.0, now_s=0.0)
    two.claim(5, pick_t_s=3.0, now_s=0.0)  # before either heard the other
    one.commit(5)  # one's plan is about to start; it has not heard two's claim yet
    a1, a2 = one.announcement(0.0), two.announcement(0.0)
    if one_first:
        assert two.hear(a1, 0.01).lost == (5,)
        assert one.hear(a2, 0.02).lost == ()
    else:
        assert one.hear(a2, 0.01).lost == ()
        assert two.hear(a1, 0.02).lost == (5,)
    assert one.holds(5) and not two.holds(5)


def test_invalid_claims_are_refused() -> None:
    one = book(1)
    assert one.claim(-1, 1.0, 0.0) is ClaimRefusal.INVALID
    assert one.claim(3, math.nan, 0.0) is ClaimRefusal.INVALID
    assert one.claim(3, 1.0, math.inf) is ClaimRefusal.INVALID
    assert not one.own_claims


def test_a_new_book_listens_before_it_claims() -> None:
    fresh = ClaimBook(2, LAPSE_S, started_s=10.0)
    assert fresh.claim(1, 12.0, now_s=10.5) is ClaimRefusal.LISTENING
    assert isinstance(fresh.claim(1, 12.0, now_s=11.0), Claim)


@pytest.mark.parametrize('one_first', [True, False])
def test_a_race_is_won_by_the_earlier_pick_whichever_message_arrives_first(
        one_first: bool) -> None:
    one, two = book(1), book(2)
    one.claim(5, pick_t_s=4.0, now_s=0.0)
    two.claim(5, pick_t_s=3.0, now_s=0.0)  # before either heard the other
    a1, a2 = one.announcement(0.0), two.announcement(0.0)
    if one_first:
        assert two.hear(a1, 0.01).lost == ()
        assert one.hear(a2, 0.02).lost == (5,)
    else:
        assert one.hear(a2, 0.01).lost == (5,)
        assert two.hear(a1, 0.02).lost == ()
    assert not one.holds(5) and two.holds(5)
    assert one.counts.lost == 1 and two.counts.lost == 0
    assert one.holder(5, 0.1) == two.holder(5, 0.1) == two.own_claims[0]


def test_a_tie_in_pick_time_goes_to_the_lower_robot_id() -> None:
    one, three = book(1), book(3)
    one.claim(9, pick_t_s=2.5, now_s=0.0)
    three.claim(9, pick_t_s=2.5, now_s=0.0)
    exchange(three, one, now_s=0.0)
    assert one.holds(9) and not three.holds(9)


def test_a_claim_is_confirmed_only_once_every_live_peer_acknowledged_it() -> None:
    one, two, three = book(1), book(2), book(3)
    exchange(one, two, three, now_s=0.0)  # everyone knows everyone
    one.claim(4, pick_t_s=5.0, now_s=0.1)
    assert not one.confirmed(4, 0.1)  # not announced yet
    carried = one.announcement(0.1)
    two.hear(carried, 0.12)
    assert not one.confirmed(4, 0.12)
    one.hear(two.announcement(0.13), 0.14)
    assert not one.confirmed(4, 0.14)  # three has not heard it
    lost_by_three = three.announcement(0.13)  # sent before three heard the claim: no ack
    one.hear(lost_by_three, 0.14)
    assert not one.confirmed(4, 0.14)
    outcome = three.hear(carried, 0.15)
    assert outcome.acknowledge  # news: announce early
    one.hear(three.announcement(0.16), 0.17)
    assert one.confirmed(4, 0.17)


def test_a_lost_announcement_is_repaired_by_the_next_one() -> None:
    one, two = book(1), book(2)
    exchange(one, two, now_s=0.0)
    one.claim(8, pick_t_s=2.0, now_s=0.1)
    one.announcement(0.1)  # lost on the way
    assert not two.held_by_others(8, 0.15)
    two.hear(one.announcement(0.2), 0.2)  # the heartbeat carries it again
    assert two.held_by_others(8, 0.2)
    one.hear(two.announcement(0.25), 0.25)
    assert one.confirmed(8, 0.25)


def test_out_of_order_own_and_malformed_announcements_are_ignored() -> None:
    one, two = book(1), book(2)
    two.claim(1, 3.0, 0.0)
    old = two.announcement(0.0)
    two.release(1)
    new = two.announcement(0.1)
    assert one.hear(new, 0.1).ignored == ''
    assert 'out of order' in one.hear(old, 0.11).ignored
    assert not one.held_by_others(1, 0.11)  # the late, older set did not bring the claim back
    assert one.hear(one.announcement(0.2), 0.2).ignored == 'own announcement'
    forged = Announcement(2, 0.3, 99, (Claim(3, 1, 3.0, 0.0),))
    assert 'malformed' in one.hear(forged, 0.3).ignored
    nan = Announcement(2, math.nan, 100)
    assert 'malformed' in one.hear(nan, 0.3).ignored
    assert one.counts.announcements_ignored == 4


def test_a_restarted_peer_counting_from_one_again_is_heard() -> None:
    one = book(1)
    old_two = book(2)
    for t_s in (0.0, 0.1, 0.2):
        one.hear(old_two.announcement(t_s), t_s)
    restarted = ClaimBook(2, LAPSE_S, started_s=0.5)
    restarted_first = restarted.announcement(0.6)
    assert restarted_first.sequence == 1
    assert one.hear(restarted_first, 0.6).ignored == ''


def test_a_silent_peer_lapses_with_its_claims_and_frees_its_pieces() -> None:
    one, two = book(1), book(2)
    two.claim(3, pick_t_s=1.5, now_s=0.0)
    two.claim(4, pick_t_s=1.8, now_s=0.0)
    exchange(one, two, now_s=0.0)
    assert one.claim(3, 2.0, now_s=0.5) is ClaimRefusal.HELD
    assert one.expire(now_s=0.9) == ()
    assert one.expire(now_s=1.01) == (2,)  # not heard for more than lapse_s
    assert one.counts.peers_lapsed == 1 and one.counts.claims_lapsed == 2
    assert one.peers == ()
    assert isinstance(one.claim(3, 2.0, now_s=1.01), Claim)


def test_a_silent_peer_does_not_hold_up_confirmation() -> None:
    one, two = book(1), book(2)
    exchange(one, two, now_s=0.0)
    one.claim(6, pick_t_s=3.0, now_s=0.5)
    one.announcement(0.5)
    assert not one.confirmed(6, 0.9)
    assert one.confirmed(6, 1.01)  # two has not been heard for lapse_s: not live


def test_own_claims_expire_long_after_their_pick_and_release_counts() -> None:
    one = book(1, stale_after_s=5.0)
    one.claim(1, pick_t_s=2.0, now_s=0.0)
    one.claim(2, pick_t_s=2.0, now_s=0.0)
    assert one.release(2) and not one.release(2)
    one.expire(now_s=6.9)
    assert one.holds(1)
    one.expire(now_s=7.1)
    assert not one.holds(1)
    assert (one.counts.claimed, one.counts.released, one.counts.expired) == (2, 1, 1)


def test_a_new_plan_for_a_held_piece_updates_its_pick_and_keeps_its_confirmation() -> None:
    one, two = book(1), book(2)
    exchange(one, two, now_s=0.0)
    one.claim(2, pick_t_s=3.0, now_s=0.1)
    exchange(one, two, now_s=0.1)
    exchange(one, two, now_s=0.2)
    assert one.confirmed(2, 0.2)
    claim = one.claim(2, pick_t_s=3.4, now_s=0.3)
    assert isinstance(claim, Claim) and claim.pick_t_s == 3.4 and claim.claimed_t_s == 0.1
    assert one.confirmed(2, 0.3) and one.counts.claimed == 1


@pytest.mark.parametrize('bad', [{'lapse_s': 0.0}, {'lapse_s': math.nan},
                                 {'stale_after_s': -1.0}, {'started_s': math.inf}])
def test_bad_settings_are_refused(bad: dict[str, float]) -> None:
    settings = {'lapse_s': 1.0, **bad}
    with pytest.raises(ValueError):
        ClaimBook(1, **settings)


# -- a line over a lossy network --------------------------------------------------------------


@dataclass(order=True)
class _Delivery:
    t_s: float
    order: int
    to: int = field(compare=False)
    announcement: Announcement = field(compare=False)


class _Network:
    """Announcements reach each listener after a random latency, or never (lost); they may
    overtake one another."""

    def __init__(self, rng: random.Random, loss: float, max_latency_s: float) -> None:
        self.rng, self.loss, self.max_latency_s = rng, loss, max_latency_s
        self.queue: list[_Delivery] = []
        self.sent = 0

    def send(self, announcement: Announcement, now_s: float, robots: list[int]) -> None:
        for to in robots:
            if to == announcement.robot_id or self.rng.random() < self.loss:
                continue
            self.sent += 1
            t_s = now_s + self.rng.uniform(0.0, self.max_latency_s)
            heapq.heappush(self.queue, _Delivery(t_s, self.sent, to, announcement))

    def due(self, now_s: float) -> list[_Delivery]:
        out = []
        while self.queue and self.queue[0].t_s <= now_s:
            out.append(heapq.heappop(self.queue))
        return out


def _run_line(seed: int, robots: int, loss: float, max_latency_s: float,
              silent_from_s: dict[int, float] | None = None,
              gap_s: float = 2.0, every_s: float = 0.4,
              confirm: bool = True, commit_lead_s: float | None = None,
              ) -> tuple[dict[int, list[int]], dict[int, ClaimBook]]:
    """A line of ``robots`` along the belt: a piece reaches robot i's reach (i - 1) x ``gap_s``
    after robot 1's (the reach lasts 0.6 s: below 0.6 s of gap, two robots reach it at once); a
    piece arrives about every ``every_s``, a pick keeps a robot busy 1 s. Each robot tries for
    free pieces in reach, waits for its claim's confirmation (if ``confirm``) and picks at its
    predicted time; it announces every 0.1 s and at every change. With ``commit_lead_s``, a
    robot also tries for pieces held uncommitted by a later pick than its own, and commits its
    claim that long before its pick, once confirmed. Returns who picked what, and the books."""
    rng = random.Random(seed)
    ids = list(range(1, robots + 1))
    books = {i: ClaimBook(i, lapse_s=0.5, started_s=0.0) for i in ids}
    net = _Network(rng, loss, max_latency_s)
    arrivals = {piece: 1.0 + every_s * piece + rng.uniform(0.0, 0.3) for piece in range(60)}
    picked: dict[int, list[int]] = {}
    busy_until = dict.fromkeys(ids, 0.0)
    plans: dict[int, tuple[int, float]] = {}  # robot -> (piece, pick time)
    silent = silent_from_s or {}
    dt = 0.01
    for step in range(int(40.0 / dt)):
        now = step * dt
        for delivery in net.due(now):
            if now >= silent.get(delivery.to, math.inf):
                continue
            listener = books[delivery.to]
            outcome = listener.hear(delivery.announcement, now)
            if outcome.lost and delivery.to in plans and plans[delivery.to][0] in outcome.lost:
                del plans[delivery.to]  # dropped before execution
            if outcome.acknowledge:
                net.send(listener.announcement(now), now, ids)
        for i in ids:
            if now >= silent.get(i, math.inf):
                continue
            b = books[i]
            b.expire(now)
            changed = False
            if i in plans:
                piece, pick_t_s = plans[i]
                if commit_lead_s is not None and now >= pick_t_s - commit_lead_s \
                        and (b.confirmed(piece, now) or not confirm):
                    changed = b.commit(piece)
                if now >= pick_t_s:
                    del plans[i]
                    if b.confirmed(piece, now) or not confirm and b.holds(piece):
                        picked.setdefault(piece, []).append(i)
                        busy_until[i] = now + 1.0
                    b.release(piece)
                    changed = True
            elif now >= busy_until[i]:
                reach_from = {p: t + gap_s * (i - 1) for p, t in arrivals.items()}
                before = b.pick_before(now) if commit_lead_s is not None else {}
                free = [p for p, t in sorted(reach_from.items(), key=lambda kv: kv[1])
                        if t - 0.6 <= now <= t and p not in picked
                        and (p in before or not b.held_by_others(p, now))]
                if free:
                    piece = free[0]
                    pick_t_s = reach_from[piece] + 0.5 + rng.uniform(-0.3, 0.3)
                    if pick_t_s < before.get(piece, math.inf) \
                            and isinstance(b.claim(piece, pick_t_s, now), Claim):
                        plans[i] = (piece, pick_t_s)
                        changed = True
            if changed or step % 10 == i % 10:
                net.send(b.announcement(now), now, ids)
    return picked, books


@pytest.mark.parametrize('seed', range(12))
@pytest.mark.parametrize('loss', [0.0, 0.3])
def test_no_piece_is_picked_twice_over_a_lossy_late_network(seed: int, loss: float) -> None:
    picked, books = _run_line(seed, robots=3, loss=loss, max_latency_s=0.08)
    assert picked, 'the line picked nothing'
    twice = {piece: by for piece, by in picked.items() if len(by) > 1}
    assert not twice
    assert len({r for by in picked.values() for r in by}) >= 2  # downstream takes what is left


@pytest.mark.parametrize('seed', range(12))
@pytest.mark.parametrize('max_latency_s', [0.08, 0.25])
def test_taking_over_uncommitted_claims_picks_no_piece_twice(seed: int,
                                                              max_latency_s: float) -> None:
    picked, books = _run_line(seed, robots=3, loss=0.3, max_latency_s=max_latency_s,
                              gap_s=0.2, commit_lead_s=0.3)
    assert picked and all(len(by) == 1 for by in picked.values())


def test_pieces_are_taken_over_and_the_holders_drop_them() -> None:
    taken = lost = 0
    for seed in range(12):
        _, books = _run_line(seed, robots=3, loss=0.3, max_latency_s=0.08, gap_s=0.2,
                             commit_lead_s=0.3)
        taken += sum(b.counts.taken_over for b in books.values())
        lost += sum(b.counts.lost for b in books.values())
    assert taken > 0 and lost > 0, 'no take-over occurred: the test does not test what it says'


@pytest.mark.parametrize('max_latency_s', [0.25, 0.8])
def test_races_happen_on_a_late_network_and_are_resolved(max_latency_s: float) -> None:
    lost = 0
    for seed in range(12):
        picked, books = _run_line(seed, robots=3, loss=0.3, max_latency_s=max_latency_s,
                                  gap_s=0.2)
        assert all(len(by) == 1 for by in picked.values())
        lost += sum(b.counts.lost for b in books.values())
    assert lost > 0, 'no race occurred: the test does not test what it says'


def test_without_waiting_for_confirmation_late_messages_make_double_picks() -> None:
    twice = 0
    for seed in range(12):
        picked, _ = _run_line(seed, robots=3, loss=0.3, max_latency_s=0.8, gap_s=0.2,
                              confirm=False)
        twice += sum(len(by) > 1 for by in picked.values())
    assert twice > 0  # what the confirmation prevents in the test above, at 0.8 s


def test_a_robot_that_goes_silent_lapses_and_the_others_take_its_pieces() -> None:
    every_s = 2.0  # robot 1 alone takes the whole stream

    def late_by_two(picked: dict[int, list[int]]) -> int:
        return sum(by == [2] and 1.0 + every_s * p > 16.0 for p, by in picked.items())

    both, _ = _run_line(3, robots=2, loss=0.1, max_latency_s=0.05, every_s=every_s)
    picked, books = _run_line(3, robots=2, loss=0.1, max_latency_s=0.05, every_s=every_s,
                              silent_from_s={1: 15.0})
    assert all(len(by) == 1 for by in picked.values())
    assert books[2].counts.peers_lapsed == 1
    assert not [p for p, by in picked.items() if by == [1] and 1.0 + every_s * p > 16.0]
    assert late_by_two(both) == 0
    assert late_by_two(picked) >= 8  # robot 2 took the stream once robot 1 went silent
