"""Claiming between the trees of a line: two robots on fake cells that queue the same pieces."""

from __future__ import annotations

from fakes import FakeCell, FakeClock, FakePending

from raapwaste_bt.claiming import LineClaims
from raapwaste_bt.config import SortingConfig
from raapwaste_bt.ports import PlanReply, PlanTicket, Ports
from raapwaste_bt.tree import create_root
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_line.claims import ClaimBook

HOME = JointStateSample(('j1', 'j2'), (0.0, 0.0))


class Line:
    """Robots on one fake clock; an announcement reaches the others at once."""

    def __init__(self, robots: int, queue: list[int], lapse_s: float = 1.0) -> None:
        self.clock = FakeClock(100.0)
        self.cells = [FakeCell(clock=self.clock, queue=list(queue)) for _ in range(robots)]
        self.claims = [LineClaims(ClaimBook(k + 1, lapse_s, started_s=100.0 - lapse_s),
                                  self.clock, cell, cell, self.exchange)
                       for k, cell in enumerate(self.cells)]
        self.silent: set[int] = set()
        self.roots = [create_root(Ports(self.clock, claims, claims, cell, cell, cell,
                                        blackboard=f'/robot{k + 1}/sorting'),
                                  SortingConfig(wait_at_home=False))
                      for k, (claims, cell) in enumerate(zip(self.claims, self.cells))]

    def exchange(self) -> None:
        pending = [k for k in range(len(self.claims)) if k not in self.silent]
        while pending:
            speaker = pending.pop(0)
            announcement = self.claims[speaker].announcement()
            for k, listener in enumerate(self.claims):
                if k != speaker and k not in self.silent and listener.hear(announcement):
                    pending.append(k)

    def run(self, seconds: float, dt_s: float = 0.05) -> None:
        for step in range(int(round(seconds / dt_s))):
            self.clock.t_s += dt_s
            for k, root in enumerate(self.roots):
                if k not in self.silent:
                    root.tick_once()
            if step % 2 == 0:
                self.exchange()
            for k, claims in enumerate(self.claims):
                if k not in self.silent:
                    claims.poll()

    def executed(self, robot: int) -> list[int]:
        return [e.plan.object_id for e in self.cells[robot].executions
                if not e.home and not e.cancelled]


def test_two_robots_share_the_queue_and_never_run_one_piece_twice() -> None:
    line = Line(2, [1, 2, 3, 4, 5, 6])
    line.run(20.0)
    first, second = line.executed(0), line.executed(1)
    assert first and second
    assert not set(first) & set(second)
    assert sorted(first + second) == [1, 2, 3, 4, 5, 6]
    # The second asked with the first's pieces excluded.
    assert any(1 in exclude for _, _, exclude in line.cells[1].requests)
    assert all(c.stats.lost_after_start == 0 for c in line.claims)


def test_a_taken_piece_stays_claimed_and_a_failed_one_is_freed_for_the_other() -> None:
    line = Line(2, [1])
    line.cells[0].outcomes[1] = Outcome.CONTROLLER_FAILED
    line.cells[1].queue = []  # the second robot does not see piece 1 yet
    line.run(3.0)
    assert line.executed(0) == [1]
    assert not line.claims[0].book.holds(1)  # failed: released
    line.cells[0].queue = []
    line.cells[1].queue = [1]
    line.run(3.0)
    assert line.executed(1) == [1]
    assert line.claims[1].book.holds(1)  # taken: kept until stale
    assert line.claims[1].stats.taken == 1
    assert line.claims[0].book.held_by_others(1, line.clock.now_s())


def test_a_plan_for_a_piece_another_robot_claimed_meanwhile_is_dropped() -> None:
    line = Line(2, [7])
    ticket = PlanTicket(7, 101.0, 103.0, HOME, grasp_time_s=101.5)
    late = FakePending(PlanReply(ticket), ready=False)
    asked: list[tuple[object, ...]] = []

    class Slow:
        def request(self, *args: object) -> FakePending[PlanReply]:
            asked.append(args)
            return late

    slow = LineClaims(line.claims[1].book, line.clock, Slow(), line.cells[1], line.exchange)
    reply = slow.request(HOME, 101.0, ())
    line.claims[0].book.claim(7, 100.9, line.clock.now_s())
    line.exchange()
    late.ready = True
    assert reply.done() and reply.result().plan is None
    assert 'held by another robot' in reply.result().reason
    assert slow.stats.plans_refused == 1
    # its scheduler claimed the piece for the refused plan: the next request releases it
    # there (the other robot may still fail it), once
    slow.request(HOME, 102.0, ())
    slow.request(HOME, 102.5, (), (), (3,))
    assert [args[4] for args in asked] == [(), (7,), (3,)]


def test_a_race_lost_cancels_the_losers_plan_before_it_starts() -> None:
    line = Line(2, [])
    early, late = (PlanTicket(9, 101.0, 103.0, HOME, grasp_time_s=t) for t in (101.2, 101.6))
    for claims, ticket in zip(line.claims, (early, late)):
        claims.book.claim(9, ticket.grasp_time_s, line.clock.now_s())  # before hearing
    handles = [claims.execute(ticket) for claims, ticket in zip(line.claims, (early, late))]
    line.exchange()
    assert not handles[0].done() and handles[1].done()  # the later pick lost
    assert line.claims[1].stats.cancelled_before_start == 1
    assert line.claims[0].book.holds(9) and not line.claims[1].book.holds(9)


def test_an_uncommitted_plan_is_taken_over_by_a_sooner_pick_and_cancelled() -> None:
    line = Line(2, [])
    downstream = PlanTicket(9, 103.0, 105.0, HOME, grasp_time_s=103.5)  # a plan ahead
    line.claims[1].book.claim(9, 103.5, line.clock.now_s())
    queued = line.claims[1].execute(downstream)
    line.exchange()
    line.cells[0].queue = [9]
    reply = line.claims[0].request(HOME, 101.0, ())
    assert line.cells[0].pick_before[-1] == ((9, 103.5),)
    assert reply.result().plan is not None  # grasps at 101.0: sooner
    assert line.claims[0].book.counts.taken_over == 1
    assert queued.done() and not line.claims[1].book.holds(9)
    assert line.claims[1].stats.cancelled_before_start == 1
    assert line.claims[1].stats.lost_after_start == 0


def test_a_claim_commits_before_its_plan_starts_and_then_stands() -> None:
    line = Line(2, [])
    line.claims[1].book.claim(9, 101.6, line.clock.now_s())
    line.claims[1].execute(PlanTicket(9, 101.0, 103.0, HOME, grasp_time_s=101.6))
    line.exchange()
    assert not line.claims[1].book.own_claims[0].committed  # 1 s before its start
    line.clock.t_s = 100.75
    line.claims[1].poll()  # within claim_commit_lead_s (0.3 s) of the start: commits
    assert line.claims[1].book.own_claims[0].committed
    line.cells[0].queue = [9]
    reply = line.claims[0].request(HOME, 100.8, ())
    assert 9 in line.cells[0].requests[-1][2] and line.cells[0].pick_before[-1] == ()
    assert reply.result().plan is None


def test_a_silent_robot_lapses_and_the_other_takes_its_pieces() -> None:
    line = Line(2, [1, 2, 3, 4, 5, 6, 7, 8], lapse_s=0.5)
    line.cells[1].queue = []
    line.run(1.0)
    assert line.executed(0)
    held = {c.object_id for c in line.claims[0].book.own_claims}
    line.silent.add(0)
    line.cells[1].queue = [1, 2, 3, 4, 5, 6, 7, 8]
    line.run(25.0)
    assert line.claims[1].book.counts.peers_lapsed == 1
    assert line.claims[1].book.counts.claims_lapsed == len(held) > 0
    assert set(line.executed(1)) >= set(range(1, 9)) - set(line.executed(0))


def networked(line: Line, robot: int) -> LineClaims:
    """Robot ``robot``'s claiming as over a network: its plans wait for confirmation, and its
    announcements go out only when the test delivers them."""
    claims = line.claims[robot]
    return LineClaims(claims.book, line.clock, line.cells[robot], line.cells[robot],
                      await_confirmation=True)


def test_over_a_network_a_plan_waits_for_its_claim_to_be_confirmed() -> None:
    line = Line(2, [])
    first = networked(line, 0)
    line.exchange()  # each has heard the other once: a live peer must acknowledge
    ticket = PlanTicket(5, 101.0, 103.0, HOME, grasp_time_s=101.5)
    first.book.claim(5, ticket.grasp_time_s, line.clock.now_s())
    handle = first.execute(ticket)
    assert not handle.done() and line.cells[0].executions == []  # held back
    line.claims[1].hear(first.announcement())  # the peer hears the claim ...
    first.hear(line.claims[1].announcement())  # ... and acknowledges it
    assert [e.plan.object_id for e in line.cells[0].executions] == [5]  # sent at once
    assert first.stats.unconfirmed_at_start == 0


def test_over_a_network_a_claim_commits_only_once_confirmed() -> None:
    line = Line(2, [])
    first = networked(line, 0)
    line.exchange()
    ticket = PlanTicket(5, 100.2, 103.0, HOME, grasp_time_s=100.7)  # starts within the lead
    first.book.claim(5, ticket.grasp_time_s, line.clock.now_s())
    first.execute(ticket)
    first.poll()
    assert not first.book.own_claims[0].committed  # not confirmed: the plan may yet be void
    line.claims[1].hear(first.announcement())
    first.hear(line.claims[1].announcement())  # the acknowledgement: sent, and committed
    assert line.cells[0].executions and first.book.own_claims[0].committed


def test_over_a_network_a_plan_not_confirmed_by_its_start_is_void_and_frees_its_claim() -> None:
    line = Line(2, [])
    first = networked(line, 0)
    line.exchange()
    ticket = PlanTicket(5, 100.5, 102.0, HOME, grasp_time_s=101.0)
    first.book.claim(5, ticket.grasp_time_s, line.clock.now_s())
    handle = first.execute(ticket)
    first.announcement()  # lost: the peer never acknowledges
    line.clock.t_s = 100.6
    assert handle.done() and handle.result().outcome is Outcome.CANCELLED
    assert 'not confirmed' in handle.result().message
    assert line.cells[0].executions == []
    first.poll()
    assert not first.book.holds(5) and first.stats.unconfirmed_at_start == 1


def test_a_claim_kept_shorter_than_the_ride_past_the_line_downstream_is_refused() -> None:
    import pytest

    from raapwaste_bt.config import check_claim_keep

    config = SortingConfig(claim_keep_s=30.0)
    check_claim_keep(config, 6.0, 0.3)  # 20 s of ride + 10 s: just enough
    check_claim_keep(SortingConfig(claim_keep_s=1.0), 0.0, 0.3)  # the last robot: none
    with pytest.raises(ValueError, match=r'claim_keep_s = 30 s .* allowed \[37, 3600\]'):
        check_claim_keep(config, 8.0, 0.3)
