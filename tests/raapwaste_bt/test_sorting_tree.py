"""The sorting tree with fake ports: sorting, pipelining, recovery from a missed grasp."""

from __future__ import annotations

import py_trees
import pytest

from raapwaste_bt.config import SortingConfig
from raapwaste_bt.tree import create_root, snapshot
from raapwaste_executor.records import Outcome
from tests.raapwaste_bt.fakes import PLAN_DURATION_S, FakeCell, run

CONFIG = SortingConfig(max_attempts=2)
EARLY = SortingConfig(max_attempts=2, prefetch_lead_s=PLAN_DURATION_S)
"""The next plan asked for as soon as a plan runs: in flight, or waiting at the executor, when
the running plan's grasp misses (a fake grasp is verified 0.6 s into the plan)."""


def stats() -> dict[str, int]:
    return py_trees.blackboard.Blackboard.get('/sorting/stats')


def test_objects_are_sorted_one_after_another() -> None:
    cell = FakeCell()
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 10.0, until=lambda: stats()['sorted'] >= 3)
    assert stats()['sorted'] == 3 and stats()['failed'] == 0
    assert [e.plan.object_id for e in cell.executions[:3]] == [1, 2, 3]


def test_the_next_plan_is_requested_while_the_current_one_runs() -> None:
    cell = FakeCell()
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 5.0, until=lambda: len(cell.requests) >= 2)
    first = cell.executions[0]
    assert not first.done(), 'the second request must come while the first plan runs'
    start_state, start_time_s, exclude = cell.requests[1]
    assert start_state == first.plan.end_state
    assert start_time_s == pytest.approx(first.plan.end_time_s + CONFIG.handover_margin_s)
    assert 1 in exclude
    # The pipelined plan is the one executed next, with no fresh request in between: sent to
    # the executor at once, to wait there behind the running one (queue_next_plan).
    run(root, cell, 5.0, until=lambda: len(cell.executions) >= 2)
    assert not first.done(), 'the pipelined plan goes to the executor while the first runs'
    assert cell.executions[1].plan.start_time_s == pytest.approx(start_time_s)
    run(root, cell, 10.0, until=lambda: stats()['pipelined'] >= 1)
    assert len(cell.requests) == 2 and len(cell.executions) == 2
    assert stats()['pipelined'] == 1 and stats()['sorted'] == 1


@pytest.mark.parametrize('lead_s', [0.5, 1.5])
def test_the_next_plan_is_asked_for_prefetch_lead_s_before_the_running_one_ends(
        lead_s: float) -> None:
    cell = FakeCell()
    root = create_root(cell.ports(), SortingConfig(max_attempts=2, prefetch_lead_s=lead_s))
    asked_at: list[float] = []

    def asked() -> bool:
        if len(cell.requests) >= 2 and not asked_at:
            asked_at.append(cell.clock.now_s())
        return bool(asked_at)

    run(root, cell, 5.0, until=asked)
    first = cell.executions[0]
    assert not first.done(), 'the next plan is still asked for while the first runs'
    # no sooner than the lead before the end (a tree tick, 0.05 s, later at most)
    assert first.plan.end_time_s - lead_s <= asked_at[0] <= first.plan.end_time_s - lead_s + 0.051
    run(root, cell, 5.0, until=lambda: stats()['pipelined'] >= 1)
    assert stats()['pipelined'] == 1 and len(cell.requests) == 2


def test_a_lead_beyond_the_plan_asks_for_the_next_plan_as_soon_as_it_runs() -> None:
    cell = FakeCell()
    root = create_root(cell.ports(), SortingConfig(max_attempts=2, prefetch_lead_s=600.0))
    run(root, cell, 5.0, until=lambda: len(cell.requests) >= 2)
    assert cell.clock.now_s() <= cell.executions[0].plan.start_time_s + 0.051


def test_without_the_queue_the_pipelined_plan_goes_after_the_result() -> None:
    cell = FakeCell()
    # Without the queue the first pause must cover the result's way and the next goal's, a
    # tick each here (0.05 s), before any lag is measured: more than the default margin.
    config = SortingConfig(max_attempts=2, queue_next_plan=False, handover_margin_s=0.15)
    root = create_root(cell.ports(), config)
    run(root, cell, 10.0, until=lambda: len(cell.executions) >= 2)
    assert cell.executions[0].done() and len(cell.requests) == 2
    assert stats()['pipelined'] == 1


def test_a_queued_plan_is_cancelled_when_the_plan_before_it_fails() -> None:
    cell = FakeCell(outcomes={1: Outcome.CONTROLLER_FAILED})
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 10.0, until=lambda: 'home' in cell.log)
    first, queued = cell.executions[0], cell.executions[1]
    assert queued.plan.start_time_s > first.plan.end_time_s
    assert queued.cancelled, 'the queued plan starts where the failed one should have ended'


def test_a_missed_grasp_releases_goes_home_replans_and_skips_after_n_tries() -> None:
    cell = FakeCell(unreachable={1})
    root = create_root(cell.ports(), EARLY)
    run(root, cell, 30.0, until=lambda: 'request exclude=[1]' in cell.log and
        cell.log[-1] == 'execute 2')
    log = [entry for entry in cell.log if not entry.startswith('prefetch')]
    # The prefetched plan for object 2 waits at the executor; the missed grasp cancels the
    # running plan and then the queued one (it starts where the failed one should have ended).
    attempt = ['execute 1', 'execute 2', 'cancel', 'cancel', 'release', 'home']
    assert log[:14] == ['request exclude=[]', *attempt, 'request exclude=[]', *attempt]
    assert log[14:16] == ['request exclude=[1]', 'execute 2']
    assert stats()['missed_grasps'] == 2 and stats()['skipped'] == 1
    assert py_trees.blackboard.Blackboard.get('/sorting/excluded') == (1,)


@pytest.mark.parametrize('cell', [
    # the answer for the plan after object 1 comes once its grasp has missed and the robot is
    # on its way home
    FakeCell(unreachable={1}, prefetch_delay_s=1.3),
    # the first prefetch finds nothing, and its retry falls in the recovery after the miss
    FakeCell(unreachable={1}, prefetch_empty_until_s=101.2),
], ids=['answered after the miss', 'retried during the way home'])
def test_after_a_miss_no_plan_from_the_failed_plan_is_queued_behind_the_way_home(
        cell: FakeCell) -> None:
    # Such a plan starts at object 1's place, where the robot never gets: the next plan must
    # be asked afresh, from home.
    root = create_root(cell.ports(), EARLY)
    run(root, cell, 30.0, until=lambda: cell.log.count('home') >= 1 and
        cell.log[-1].startswith('execute'))
    after_home = cell.log[cell.log.index('home') + 1:]
    assert after_home[0] == 'request exclude=[]', cell.log
    assert [e for e in after_home if e.startswith('execute')] == [cell.log[-1]]


def test_an_answer_that_came_after_the_miss_is_released_and_its_object_sorted() -> None:
    # The prefetched plan for object 2 comes while the robot recovers from missing 1: the
    # tree no longer wants it, so the next request releases object 2 at the scheduler.
    cell = FakeCell(unreachable={1}, prefetch_delay_s=1.3)
    root = create_root(cell.ports(), EARLY)
    run(root, cell, 30.0, until=lambda: stats()['sorted'] >= 1)
    assert any(2 in released for released in cell.releases)
    assert [e.plan.object_id for e in cell.executions if not e.cancelled][0] == 2


def test_a_failed_execution_is_recovered_and_the_dropped_plan_planned_again() -> None:
    # The plan fails after its grasp held: where the piece fell is unknown, so it is not
    # planned again; the plan queued behind it never ran, so its object is.
    cell = FakeCell(outcomes={1: Outcome.CONTROLLER_FAILED})
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 30.0, until=lambda: stats()['sorted'] >= 1)
    assert cell.log.count('execute 1') == 1 and cell.log.count('home') == 1
    # The way home is not cancelled when the tree leaves the failed attempt behind.
    assert cell.log[cell.log.index('home') + 1] != 'cancel'
    assert (2,) in cell.releases and stats()['retried'] == 0
    sorted_first = next(e for e in cell.executions if not e.cancelled and e.plan.object_id != 1)
    assert sorted_first.plan.object_id == 2


def test_a_plan_that_failed_before_its_grasp_is_planned_again() -> None:
    cell = FakeCell(outcomes={1: Outcome.LATE})
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 30.0, until=lambda: stats()['sorted'] >= 2)
    assert cell.log.count('execute 1') == 2 and stats()['retried'] == 1
    assert [r for r in cell.releases if 1 in r] == [(1,)]


def test_a_late_plan_needs_no_return_home() -> None:
    cell = FakeCell(outcomes={1: Outcome.LATE})
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 30.0, until=lambda: stats()['sorted'] >= 1)
    assert 'home' not in cell.log and cell.released == 2


def test_an_empty_queue_is_asked_again_after_the_retry_period() -> None:
    cell = FakeCell(queue=[])
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 2.0)
    assert 3 <= len(cell.requests) <= 2.0 / CONFIG.retry_period_s + 1
    assert stats()['failed'] == 0


def test_with_no_plan_the_robot_moves_home_once_and_waits_there() -> None:
    cell = FakeCell(queue=[])
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 3.0)
    log = [entry for entry in cell.log if not entry.startswith('prefetch')]
    assert log[:3] == ['request exclude=[]', 'home', 'request exclude=[]']
    assert log.count('home') == 1, 'at home it stays until a plan has run'
    assert stats()['waits_at_home'] == 1
    cell.queue.append(1)  # a piece arrives: sorted from home, then home again once
    run(root, cell, 6.0, until=lambda: stats()['sorted'] >= 1)
    run(root, cell, 3.0)
    assert cell.log.count('home') == 2 and stats()['waits_at_home'] == 2


def test_without_wait_at_home_the_robot_stays_where_it_is() -> None:
    cell = FakeCell(queue=[])
    root = create_root(cell.ports(), SortingConfig(wait_at_home=False))
    run(root, cell, 3.0)
    assert 'home' not in cell.log and stats()['waits_at_home'] == 0


def test_the_snapshot_shows_each_behaviour_and_its_status() -> None:
    cell = FakeCell()
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 1.0)
    text = snapshot(root)
    for name in ('Sorting controller', 'Obtain plan', 'Execute plan', 'Verify grasp',
                 'Return home'):
        assert name in text
    assert PLAN_DURATION_S > 0


def test_a_gripper_state_older_than_the_grasp_is_no_evidence_of_a_miss() -> None:
    from raapwaste_bt.ports import GripperStatus

    cell = FakeCell(unreachable={1})
    stale = GripperStatus(False, stamp_s=0.0)
    cell.status = lambda: stale  # type: ignore[method-assign]
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 2.0 * PLAN_DURATION_S, until=lambda: stats()['placed_unverified'] >= 1)
    assert stats()['missed_grasps'] == 0 and 'cancel' not in cell.log
    assert stats()['sorted'] == 0  # nor evidence of the grasp: not counted as sorted


def test_while_the_protective_stop_is_latched_no_plan_is_requested_or_sent() -> None:
    cell = FakeCell()
    root = create_root(cell.ports(), CONFIG)
    run(root, cell, 10.0, until=lambda: stats()['sorted'] >= 1)
    cell.stop_reason = '/raapwaste/protective_stop topic'
    requests, executions = len(cell.requests), len(cell.executions)
    run(root, cell, 30.0)  # the executor would refuse every plan; the tree waits instead
    assert (len(cell.requests), len(cell.executions)) == (requests, executions)
    assert stats()['protective_stops'] == 1
    assert 'waiting for a reset' in snapshot(root)
    cell.stop_reason = None  # reset
    sorted_before = stats()['sorted']
    run(root, cell, 10.0, until=lambda: stats()['sorted'] > sorted_before)
    assert stats()['sorted'] > sorted_before and len(cell.requests) > requests
