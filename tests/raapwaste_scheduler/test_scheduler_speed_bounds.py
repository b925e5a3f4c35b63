"""The approach bound at the tracking's start speed: never above Ruckig's duration, and the
screen built on it rejects only projections that fail the exact synchronisation test (or
have no plan at all), some of which the any-speed bound lets through."""

from __future__ import annotations

import numpy as np
import pytest
from ruckig import InputParameter, Result, Ruckig, RuckigError, Trajectory

from raapwaste_robots.model import JointLimits
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.bounds import rest_to_speed_s
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import PlanFailure, Stage
from raapwaste_scheduler.scheduler import downstream_limit_x_m
from tests.raapwaste_scheduler.scheduler_scenes import REAL_ROBOTS, available, grasp, scheduler

LIMITS = [(3.14, 5.0, 50.0), (6.0, 60.0, 1500.0), (2.0, 10.0, 200.0), (1.0, 5.0, 1e6)]


@pytest.mark.parametrize('v_max, a_max, j_max', LIMITS)
def test_the_bound_never_exceeds_ruckigs_duration(v_max: float, a_max: float,
                                                  j_max: float) -> None:
    limits = JointLimits(np.array([-100.0]), np.array([100.0]), np.array([v_max]),
                         np.array([a_max]), np.array([j_max]))
    otg, inp, traj = Ruckig(1), InputParameter(1), Trajectory(1)
    rng = np.random.default_rng(4)
    ratios = []
    for _ in range(1500):
        d = rng.uniform(-4.0, 4.0) * rng.choice([1.0, 0.1, 0.01])
        v = rng.uniform(-v_max, v_max) * rng.choice([1.0, 0.1])
        inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
        inp.target_position, inp.target_velocity = [d], [v]
        inp.target_acceleration = [rng.uniform(-a_max, a_max) * rng.choice([0.0, 0.1, 1.0])]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_max], [a_max], [j_max]
        try:
            if otg.calculate(inp, traj) not in (Result.Working, Result.Finished):
                continue
        except RuckigError:  # a target state no motion within the limits reaches
            continue
        bound = rest_to_speed_s(np.array([d]), np.array([v]), limits)
        loose = rest_to_speed_s(np.array([d]), np.array([v]), limits, 1e-3, 1e-2)
        assert bound[0] <= traj.duration + 1e-9 and loose[0] <= bound[0] + 1e-12
        ratios.append(bound[0] / traj.duration)
    assert len(ratios) > 1000 and np.mean(ratios) > 0.6  # a bound worth having


@pytest.mark.parametrize('name', available(REAL_ROBOTS))
def test_the_screen_rejects_only_late_projections(name: str) -> None:
    sched = scheduler(name, rule='spt', projection_count=12)
    pipe, bounds, robot = sched.pipeline, sched.bounds, sched.robot
    c = sched.config
    rng = np.random.default_rng(2)
    x_hi = downstream_limit_x_m(robot)
    times = projection_times(c.min_lead_s, c.projection_count, c.projection_step_s)
    pgs = [pg for i, x in enumerate(np.linspace(x_hi - 1.2, x_hi - 0.1, 10))
           for pg in project(grasp(i, float(x), float(rng.uniform(-0.15, 0.15)),
                                   material=('stone', 'wood', 'plastic')[i % 3]),
                             times, c.belt_speed_mps)]
    for start in (StartState(robot.home, 0.0),
                  StartState(robot.place_configurations['bin_wood'], 0.0)):
        pipe.clear_cache()
        late = bounds.surely_late(pgs, start)
        only_at_speed = 0
        for pg in (pg for pg, is_late in zip(pgs, late.tolist()) if is_late):
            assert isinstance(pipe.plan(pg, start), PlanFailure)
            reach = pipe.reach(pg)
            if isinstance(reach, PlanFailure):
                continue
            head = pipe.tracking_start(pg, reach)
            if isinstance(head, PlanFailure):
                continue
            approach_s = tj.ruckig_duration_s(start.q, head.q[0], robot.limits, head.qd[0],
                                              head.qdd[0])
            assert isinstance(approach_s, str) or isinstance(
                pipe.synchronise(pg, start, approach_s), PlanFailure)
            refined = bounds.refined_bound_s(pg, start)
            if not (isinstance(refined, PlanFailure) and
                    refined.stage is Stage.SYNCHRONISATION):
                only_at_speed += 1  # the any-speed test at the pre-grasp let it through
        assert only_at_speed > 0, 'the start speed must reject more than the any-speed bound'
