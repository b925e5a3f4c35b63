"""The lazy SPT's bounds: each level bounds the next from below on a scene spread along the
belt (objects upstream, under the robot and leaving it), and SPT still equals brute force."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import ManipulationPlan, PlanFailure, Stage
from raapwaste_scheduler.scheduler import Scheduler, downstream_limit_x_m
from tests.raapwaste_scheduler.scheduler_scenes import available, grasp, scheduler

ROBOTS = available()
SLACK_S = 1e-9


def _spread_scene(sched: Scheduler, count: int = 8) -> None:
    """``count`` objects from 1.5 m upstream of the downstream reach to just inside it."""
    rng = np.random.default_rng(7)
    x_hi = downstream_limit_x_m(sched.robot)
    for i, x in enumerate(np.linspace(x_hi - 1.5, x_hi - 0.05, count)):
        sched.push(grasp(i, float(x), float(rng.uniform(-0.15, 0.15)),
                         material=('stone', 'wood', 'plastic')[i % 3]))


@pytest.mark.parametrize('blend, in_passing, descent_blend',
                         [(0.0, False, 0.0), (0.5, False, 0.0), (0.5, True, 0.0),
                          (0.5, True, 0.5)],
                         ids=['rest', 'blended', 'blended-release-in-passing',
                              'blended-descent-too'])
@pytest.mark.parametrize('name', ROBOTS)
def test_each_bound_level_bounds_the_next_and_spt_equals_brute_force(
        name: str, blend: float, in_passing: bool, descent_blend: float) -> None:
    """Also with the transfer blended into the lift (a moving start), with the release in
    passing (a place that may take no time) and with the approach ending in the moving
    descent (a moving pre-grasp): the bounds hold."""
    sched = scheduler(name, rule='spt', projection_count=10, retreat_blend_fraction=blend,
                      release_in_passing=in_passing, descent_blend_fraction=descent_blend,
                      **({'place_drop_height_m': 0.0} if in_passing else {}))
    _spread_scene(sched)
    c, pipe, bounds = sched.config, sched.pipeline, sched.bounds
    times = projection_times(c.min_lead_s, c.projection_count, c.projection_step_s)
    start = StartState(sched.robot.home, 0.0)
    plans = []
    for _, cand in sched.queue.snapshot():
        pgs = project(cand, times, c.belt_speed_mps)
        floors, exact = bounds.pre_place_floors_s(pgs)
        for pg, floor, whole in zip(pgs, floors.tolist(), exact.tolist()):
            free = bounds.lower_bound_s(pg, start)
            placed = bounds.placement_bound_s(pg, start)
            assert isinstance(free, float)
            if placed is not None:  # the closed forms' bound: below the IK's, or it
                assert free + floor <= placed + SLACK_S
                if whole:
                    assert free + floor == pytest.approx(placed, abs=1e-5)
            refined = bounds.refined_bound_s(pg, start)
            draft = pipe.draft(pg, start)
            plan = pipe.plan(pg, start)
            assert isinstance(free, float)
            if placed is not None:
                assert free <= placed + SLACK_S
            if isinstance(refined, PlanFailure):
                assert isinstance(plan, PlanFailure)
                continue
            assert (placed if placed is not None else free) <= refined + SLACK_S
            if not isinstance(draft, PlanFailure):
                assert refined <= draft.duration_s + SLACK_S
                if isinstance(plan, ManipulationPlan):
                    assert draft.duration_s <= plan.duration_s + SLACK_S
            if isinstance(plan, ManipulationPlan):
                plans.append(plan)
    assert plans, 'the scene must have feasible plans'
    chosen = sched.decide(sched.robot.home, 0.0)
    assert isinstance(chosen, ManipulationPlan)
    assert chosen.duration_s == pytest.approx(min(p.duration_s for p in plans), abs=1e-9)


@pytest.mark.parametrize('name', ROBOTS)
def test_a_retreat_ending_out_of_reach_fails_as_a_retreat_before_its_paths(name: str) -> None:
    sched = scheduler(name, rule='spt')
    pipe, bounds, robot = sched.pipeline, sched.bounds, sched.robot
    start = StartState(robot.home, 0.0)
    x_hi = downstream_limit_x_m(robot)
    # near the downstream reach the belt carries the retreat's end out of it
    failures = []
    for x in np.arange(x_hi, x_hi - 0.4, -0.005):
        cand = grasp(0, float(x), 0.0)
        (pg,) = project(cand, [0.0], 0.0)
        result = pipe.reach(pg)
        if isinstance(result, PlanFailure) and result.stage is Stage.RETREAT:
            failures.append((pg, result))
    # the scene must come up (the belt's 0.35 m/s carries every robot's retreat out of reach
    # somewhere in its last 0.4 m), or the test would check nothing
    assert failures, f'{name}: every retreat near the downstream reach ends reachable'
    for pg, failure in failures:
        assert 'no IK for the retreat end' in failure.reason
        assert bounds.placement_bound_s(pg, start) is None  # left to the refinement to report
        assert isinstance(pipe.plan(pg, start), PlanFailure)
