"""The transfer to the bin blends into the lift: it takes over from the lift's moving state,
the plan stays within the robot's limits and continuous, and it is shorter than lift-then-
transfer at rest; the bound of a moving start holds for any start state."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from raapwaste_robots.limits import plan_limit_violation
from raapwaste_robots.model import JointLimits
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import ManipulationPlan, PlanFailure, Stage
from tests.raapwaste_scheduler.scheduler_scenes import first_plan, grasp, scheduler


def _first_plan(blend: float, name: str = 'ur5e') -> ManipulationPlan:
    return first_plan(scheduler(name, rule='spt', retreat_blend_fraction=blend))


@pytest.mark.parametrize('name', ['ur5e', 'delta', 'gantry'])
def test_a_blended_transfer_starts_moving_within_limits_and_saves_time(name: str) -> None:
    blended, at_rest = _first_plan(0.5, name), _first_plan(0.0, name)
    sched = scheduler(name)
    by_name = {s.name: s for s in blended.segments}
    retreat_end = by_name['retreat'].trajectory.points[-1]
    transfer_start = by_name['pre_place'].trajectory.points[0]
    assert np.max(np.abs(retreat_end.velocities)) > 0.1  # handed over in motion
    np.testing.assert_allclose(transfer_start.positions, retreat_end.positions, atol=1e-9)
    np.testing.assert_allclose(transfer_start.velocities, retreat_end.velocities, atol=1e-6)
    assert plan_limit_violation(blended, sched.robot.joint_names, sched.robot.limits) is None
    motion = sum(s.trajectory.duration_s for s in blended.segments)
    assert motion < sum(s.trajectory.duration_s for s in at_rest.segments)
    rest_end = {s.name: s for s in at_rest.segments}['retreat'].trajectory.points[-1]
    assert np.max(np.abs(rest_end.velocities)) < 0.05  # (finite differences at its end)


def test_the_moving_start_bound_never_exceeds_ruckigs_duration_from_any_state() -> None:
    limits = JointLimits(np.array([-10.0]), np.array([10.0]), np.array([3.0]), np.array([10.0]),
                         np.array([100.0]))
    rng = np.random.default_rng(3)
    for _ in range(300):
        q0, q1 = rng.uniform(-3.0, 3.0, 2)
        qd0 = rng.uniform(-3.0, 3.0)
        qdd0 = rng.uniform(-10.0, 10.0)
        motion = tj.ruckig_motion(np.array([q0]), np.array([q1]), limits, 0.01,
                                  qd0=np.array([qd0]), qdd0=np.array([qdd0]))
        if isinstance(motion, str):
            continue
        bound = float(tj.min_moving_to_rest_joint_s(np.array([q1 - q0]), limits)[0])
        assert bound <= motion.duration_s + 1e-9


def _refuse_moving_transfers(pipe: Any) -> list[Any]:
    """Make every transfer that starts moving collide; the list of those refused."""
    check = pipe._check_collision
    refused = []

    def moving_transfer_collides(stage: Stage, samples: Any, pg: Any) -> Any:
        if stage is Stage.PRE_PLACE and abs(samples.qd[0]).max() > 0.1:
            refused.append(samples)
            return PlanFailure(stage, 'collides (test)')
        return check(stage, samples, pg)

    pipe._check_collision = moving_transfer_collides
    return refused


def test_a_blended_transfer_that_collides_falls_back_to_the_whole_lift_at_rest() -> None:
    """When the moving transfer collides, the plan lifts all the way to rest and transfers
    from there: the lift at rest of the unblended plan, within limits."""
    sched = scheduler('ur5e', rule='spt', retreat_blend_fraction=0.5)
    pipe = sched.pipeline
    refused = _refuse_moving_transfers(pipe)
    c = sched.config
    start = StartState(sched.robot.home, 0.0)
    for pg in project(grasp(1, -0.3, 0.0), projection_times(c.min_lead_s, c.projection_count,
                                                            c.projection_step_s),
                      c.belt_speed_mps):
        plan = pipe.plan(pg, start)
        if isinstance(plan, ManipulationPlan):
            break
    else:
        raise AssertionError('no plan')
    assert refused
    at_rest = {s.name: s for s in _first_plan(0.0).segments}['retreat'].trajectory
    retreat = {s.name: s for s in plan.segments}['retreat'].trajectory
    assert retreat.duration_s == pytest.approx(at_rest.duration_s)
    assert np.max(np.abs(retreat.points[-1].velocities)) < 1e-9  # at rest
    assert plan_limit_violation(plan, sched.robot.joint_names, sched.robot.limits) is None


def _drafts_and_plans(sched: Any) -> list[tuple[Any, ManipulationPlan]]:
    c = sched.config
    start = StartState(sched.robot.home, 0.0)
    out = []
    for pg in project(grasp(1, -0.3, 0.0), projection_times(c.min_lead_s, c.projection_count,
                                                            c.projection_step_s),
                      c.belt_speed_mps):
        draft = sched.pipeline.draft(pg, start)
        if isinstance(draft, PlanFailure):
            continue
        plan = sched.pipeline.verify(draft)
        if isinstance(plan, ManipulationPlan):
            out.append((draft, plan))
    return out


@pytest.mark.parametrize('collides', [False, True], ids=['free', 'transfer-collides'])
@pytest.mark.parametrize('name', ['ur5e', 'delta', 'gantry'])
def test_a_draft_counts_the_grippers_dwell_after_its_transfer_and_still_bounds_the_plan(
        name: str, collides: bool) -> None:
    """With the release in passing, the dwell the gripper still needs after the blended
    transfer is in the draft's duration: the plan takes exactly as long when its transfer is
    free; when it collides, the whole lift and a rest-to-rest transfer replace it, and the
    draft still bounds that plan from below."""
    sched = scheduler(name, rule='spt', retreat_blend_fraction=0.5, release_in_passing=True,
                      place_drop_height_m=0.0)
    refused = _refuse_moving_transfers(sched.pipeline) if collides else []
    pairs = _drafts_and_plans(sched)
    assert bool(refused) == collides
    assert pairs, 'the grasp must have plans'
    for draft, plan in pairs:
        assert draft.duration_s <= plan.duration_s + 1e-9
        if not collides:
            assert plan.duration_s == pytest.approx(draft.duration_s, abs=1e-9)
