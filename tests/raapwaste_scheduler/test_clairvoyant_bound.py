"""The clairvoyant bound of a stream is never below what a rule sorts from it, and equals the
stream when the robot has time for every piece."""

from __future__ import annotations

import pytest

from raapwaste_scheduler.clairvoyant import clairvoyant_bound
from raapwaste_scheduler.records import ManipulationPlan
from tests.raapwaste_scheduler.scheduler_scenes import (
    REAL_ROBOTS,
    run_stream,
    scheduler,
    stream_arrivals,
)

RULES = ('fifo', 'spt', 'slack', 'lookahead')


@pytest.mark.parametrize('robot', REAL_ROBOTS)
@pytest.mark.parametrize('period_s', [1.2, 2.5])
@pytest.mark.parametrize('descent_blend', [0.0, 0.5], ids=['descent-at-rest', 'blended'])
def test_no_rule_sorts_more_than_the_bound(robot: str, period_s: float,
                                           descent_blend: float) -> None:
    """The closed loop of run_stream starts each plan at the previous one's end (no pause):
    the bound with pause 0 over the same arrivals holds every rule's count, also when the
    approach ends in the moving descent."""
    stream = stream_arrivals(12, period_s, seed=2)
    bound = clairvoyant_bound(scheduler(robot, descent_blend_fraction=descent_blend), stream,
                              duration_s=1e4, pause_s=0.0)
    assert bound.pieces == len(bound.picks) == len({p.piece for p in bound.picks})
    for rule in RULES:
        plans = run_stream(scheduler(robot, rule=rule, descent_blend_fraction=descent_blend),
                           12, period_s, seed=2)
        assert all(isinstance(p, ManipulationPlan) for p in plans)
        sorted_ids = {p.object_id for p in plans}  # type: ignore[attr-defined]
        assert len(sorted_ids) == len(plans)
        assert len(plans) <= bound.pieces, (rule, len(plans), bound.summary())


@pytest.mark.parametrize('robot', REAL_ROBOTS)
def test_a_sparse_stream_is_sorted_whole(robot: str) -> None:
    """Pieces 8 s apart: every robot has time for each, so the bound is the stream."""
    stream = stream_arrivals(5, 8.0, seed=1)
    bound = clairvoyant_bound(scheduler(robot), stream, duration_s=1e4, pause_s=0.15)
    assert bound.pickable_pieces == bound.stream_pieces == 5
    assert bound.pieces == 5


def test_the_trial_end_cuts_the_bound() -> None:
    """A piece released after the trial's end is not sorted within it."""
    stream = stream_arrivals(5, 8.0, seed=1)
    whole = clairvoyant_bound(scheduler('delta'), stream, duration_s=1e4)
    cut = clairvoyant_bound(scheduler('delta'), stream, duration_s=stream[2].t_detect_s + 1.0)
    assert cut.pieces < whole.pieces
    assert max(p.t_pick_s for p in cut.picks) < stream[2].t_detect_s + 1.0
