"""Where a blended transfer takes over from the lift: the states the pipeline infers from a few
poses' IK hold the lift's own state, and the transfer's bound from them is Ruckig's duration
of the very transfer the draft makes (so the search drafts few candidates), never above it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_robots.model import JointLimits
from raapwaste_scheduler import bounds, take_over
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.motions import StartState, shifted
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import PlanFailure
from raapwaste_scheduler.screens import stacked_grasps
from tests.raapwaste_scheduler.scheduler_scenes import REAL_ROBOTS, grasp, scheduler


def _drafts(name: str, count: int = 6) -> list:
    """Drafts of a blended transfer for objects across the belt."""
    sched = scheduler(name, rule='spt', retreat_blend_fraction=0.5)
    c = sched.config
    times = projection_times(c.min_lead_s, c.projection_count, c.projection_step_s)
    start = StartState(sched.robot.home, 0.0)
    out = []
    for i, y in enumerate(np.linspace(-0.15, 0.15, count)):
        for pg in project(grasp(i, float(sched.robot.fk(sched.robot.home)[0, 3]) - 0.3,
                                float(y)), times, c.belt_speed_mps):
            draft = sched.pipeline.draft(pg, start)
            if not isinstance(draft, PlanFailure) and draft.pre_place is not None and \
                    draft.full_retreat is not None:
                out.append((sched, draft))
                break
    assert out, f'{name}: no blended draft'
    return out


def _off(state: take_over.LiftState, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
         multi_turn: np.ndarray) -> float:
    """How far a state is from the lift's own (positions up to whole turns; accelerations
    in thousandths)."""
    dq = np.where(multi_turn, bounds.wrapped(state.q - q), state.q - q)
    return float(max(np.max(np.abs(dq)), np.max(np.abs(state.qd - qd)),
                     np.max(np.abs(state.qdd - qdd)) * 1e-3))


@pytest.mark.parametrize('name', REAL_ROBOTS)
def test_the_lifts_own_state_is_among_the_inferred_ones_and_the_bound_is_its_transfer(
        name: str) -> None:
    for sched, draft in _drafts(name):
        pipe, pg = sched.pipeline, draft.pg
        q, qd, qdd = draft.retreat.q[-1], draft.retreat.qd[-1], draft.retreat.qdd[-1]
        states = pipe.take_over_states(pg, 5)
        assert min(_off(s, q, qd, qdd, pipe._multi_turn) for s in states) < 1e-6
        place = pipe.place(pipe.bin_for(pg))
        assert not isinstance(place, PlanFailure)
        bound = pipe.pre_place_bound_s(pg, place, 5)
        assert bound <= draft.pre_place.duration_s + 1e-9
        if name != 'ur5e':
            # one IK branch within reach: the bound is the draft's own transfer. (The UR5e's
            # other branches, which a few poses cannot rule out, may transfer faster.)
            assert bound == pytest.approx(draft.pre_place.duration_s, abs=1e-4)
        # from fewer poses, looser, never above it
        assert pipe.pre_place_bound_s(pg, place, 1) <= pipe.pre_place_bound_s(pg, place, 3) \
            <= bound + 1e-9


@pytest.mark.parametrize('name', ['ur5e', 'delta'])
def test_row_velocities_agree_with_the_ik_states_where_they_are_sure(name: str) -> None:
    for sched, draft in _drafts(name):
        pipe, pg = sched.pipeline, draft.pg
        t_s, dx, dz = pipe.retreat_path
        k = pipe.take_over_index
        grasps = stacked_grasps([pg])
        rows = [sched.robot.partial_ik(shifted(grasps, dx[i], dz[i])) for i in (k - 1, k, k + 1)]
        qd = take_over.row_velocities(rows[0], rows[1], rows[2], t_s[k - 1:k + 2])[0]
        sure = ~np.any(np.isnan(qd), axis=1)
        assert sure.any()
        states = pipe.take_over_states(pg, 3)
        for row in np.flatnonzero(sure):
            match = [s for s in states
                     if np.max(np.abs(bounds.wrapped(s.q - rows[1][0, row]))) < 1e-6]
            assert match and min(np.max(np.abs(s.qd - qd[row])) for s in match) < 1e-6


def test_a_solution_no_lift_passes_counts_at_any_velocity() -> None:
    """A take-over solution with no solution of the next pose within a step: no lift goes
    through it, so its velocity is unknown and the bound takes the best there is."""
    here, far = np.array([0.0]), np.array([2.0])
    sols = {3: [here], 2: [here - 0.01], 4: [far]}
    t_s = np.linspace(0.0, 0.1, 6)
    (state,) = take_over.lift_states(lambda i: sols[i], 3, t_s, np.array([False]), 1)
    assert math.isnan(state.qd[0])
    limits = JointLimits(np.array([-5.0]), np.array([5.0]), np.array([2.0]), np.array([10.0]),
                         np.array([100.0]))
    bound = take_over.transfer_bound_s((state,), np.array([1.0]), limits, np.array([False]))
    # at full speed towards the goal, then braking: 1/2 + 2/20
    assert bound == pytest.approx(1.0 / 2.0 + 2.0 / 20.0)


def test_the_transfer_bound_never_exceeds_ruckig_from_any_lift_like_state() -> None:
    """Random one-joint and multi-turn states: the bound is at most Ruckig's duration from the
    state's own position, and from a whole turn away on a multi-turn joint."""
    limits = JointLimits(np.array([-2 * math.pi, -3.0]), np.array([2 * math.pi, 3.0]),
                         np.array([3.0, 3.0]), np.array([10.0, 10.0]),
                         np.array([200.0, 200.0]))
    turn = np.array([True, False])
    rng = np.random.default_rng(5)
    compared = 0
    for _ in range(200):
        q = rng.uniform(-2.5, 2.5, 2)
        qd, qdd = rng.uniform(-1.0, 1.0, 2), rng.uniform(-3.0, 3.0, 2)
        goal = rng.uniform(-2.5, 2.5, 2)
        bound = take_over.transfer_bound_s((take_over.LiftState(q, qd, qdd),), goal, limits,
                                           turn)
        for shift in (0.0, 2 * math.pi, -2 * math.pi):
            start = q + np.array([shift, 0.0])
            if abs(start[0]) > 2 * math.pi:
                continue
            duration = tj.ruckig_duration_s(start, goal, limits, qd0=qd, qdd0=qdd)
            if isinstance(duration, float):
                assert bound <= duration + 1e-9
                compared += 1
    assert compared > 200  # Ruckig solved most of them: the comparison is not empty
