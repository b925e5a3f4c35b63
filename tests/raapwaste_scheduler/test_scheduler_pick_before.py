"""A robot of a line plans for a piece another robot holds only with a sooner grasp."""

from __future__ import annotations

import pytest
from scheduler_scenes import grasp, scheduler

from raapwaste_scheduler.records import ManipulationPlan, NoPlan


@pytest.mark.parametrize('rule', ['fifo', 'spt'])
def test_a_deadline_keeps_only_the_grasps_before_it(rule: str) -> None:
    sched = scheduler('ur5e', rule=rule)
    home = sched.robot.home
    x_m = float(sched.robot.fk(home)[0, 3]) - 0.3
    sched.push(grasp(1, x_m))
    free = sched.decide(home, 0.0, claim=False)
    assert isinstance(free, ManipulationPlan)
    late = sched.decide(home, 0.0, claim=False, pick_before={1: free.t_pick_s + 1.0})
    assert isinstance(late, ManipulationPlan) and late.t_pick_s == free.t_pick_s
    # held by a robot picking it at the free plan's own time: a tie is not sooner
    tie = sched.decide(home, 0.0, claim=False, pick_before={1: free.t_pick_s})
    assert isinstance(tie, NoPlan) or tie.t_pick_s < free.t_pick_s
    early = sched.decide(home, 0.0, claim=False, pick_before={1: 0.0})
    assert isinstance(early, NoPlan)
    other = sched.decide(home, 0.0, claim=False, pick_before={2: 0.0})  # not queued: no effect
    assert isinstance(other, ManipulationPlan) and other.t_pick_s == free.t_pick_s
