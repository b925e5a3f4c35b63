"""Scheduling rules over the same pipeline: FIFO and SPT choose differently in a hand-built
scene, SPT is exact (equals brute force), threads and serial agree."""

from __future__ import annotations

import pytest

from raapwaste_scheduler.errors import SchedulerConfigError
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import ManipulationPlan
from raapwaste_scheduler.rules import RULES
from raapwaste_scheduler.scheduler import Scheduler
from tests.raapwaste_scheduler.scheduler_scenes import (
    available,
    grasp,
    reach_x_m,
    robot_and_world,
    scheduler,
    upstream_limit_x_m,
)

ROBOTS = available()


def _scene(sched: Scheduler) -> None:
    """Object 0 arrived first but is still upstream of the workspace; object 1 arrived later
    and is under the robot now."""
    v = sched.config.belt_speed_mps
    sched.push(grasp(0, upstream_limit_x_m(sched.robot) - 0.8 * v, 0.0, material='wood'))
    sched.push(grasp(1, reach_x_m(sched.robot), 0.05, material='stone'))


@pytest.mark.parametrize('name', ROBOTS)
def test_fifo_and_spt_choose_different_objects(name: str) -> None:
    chosen = {}
    for rule in ('fifo', 'spt'):
        sched = scheduler(name, rule=rule, projection_count=40)
        _scene(sched)
        plan = sched.decide(sched.robot.home, 0.0)
        assert isinstance(plan, ManipulationPlan), plan
        chosen[rule] = plan.object_id
    assert chosen == {'fifo': 0, 'spt': 1}


@pytest.mark.parametrize('name', ROBOTS)
def test_spt_is_exact_brute_force_agrees(name: str) -> None:
    sched = scheduler(name, rule='spt', projection_count=12)
    x = reach_x_m(sched.robot)
    for i, dx in enumerate((-0.3, -0.1, 0.1)):
        sched.push(grasp(i, x + dx, 0.03 * i, material=('stone', 'wood', 'plastic')[i]))
    c = sched.config
    times = projection_times(c.min_lead_s, c.projection_count, c.projection_step_s)
    start = StartState(sched.robot.home, 0.0)
    brute = [sched.pipeline.plan(pg, start) for _, cand in sched.queue.snapshot()
             for pg in project(cand, times, c.belt_speed_mps)]
    best = min(p.duration_s for p in brute if isinstance(p, ManipulationPlan))
    plan = sched.decide(sched.robot.home, 0.0)
    assert isinstance(plan, ManipulationPlan)
    assert plan.duration_s == pytest.approx(best, abs=1e-9)
    stats = sched.last_stats
    assert stats is not None and stats.candidates_evaluated <= stats.projections


@pytest.mark.parametrize('name', ROBOTS)
def test_every_rule_returns_a_plan_and_the_ranking_rules_order(name: str) -> None:
    durations = {}
    for rule in sorted(RULES):
        sched = scheduler(name, rule=rule)
        x = reach_x_m(sched.robot)
        for i, dx in enumerate((-0.25, -0.05, 0.1)):
            sched.push(grasp(i, x + dx, 0.0))
        plan = sched.decide(sched.robot.home, 0.0)
        assert isinstance(plan, ManipulationPlan) and plan.rule == rule
        durations[rule] = (plan.object_id, plan.duration_s)
    assert durations['spt'][1] <= durations['sspt'][1] <= durations['lpt'][1]
    assert durations['sspt'][0] != durations['spt'][0]


def test_threads_choose_the_same_plan_as_serial() -> None:
    loaded = robot_and_world('fake')
    assert loaded is not None
    robot, world = loaded
    results = []
    for mode in ('serial', 'threads'):
        sched = Scheduler(robot, world, scheduler('fake').config.replace(parallel=mode))
        _scene(sched)
        plan = sched.decide(robot.home, 0.0)
        sched.close()
        assert isinstance(plan, ManipulationPlan)
        results.append((plan.object_id, round(plan.duration_s, 9)))
    assert results[0] == results[1]


def test_unknown_rule_is_a_config_error_naming_the_parameter() -> None:
    sched = scheduler('fake')
    with pytest.raises(SchedulerConfigError, match='rule'):
        sched.set_rule('random')
    sched.set_rule('FIFO')
    assert sched.rule.name == 'fifo'
