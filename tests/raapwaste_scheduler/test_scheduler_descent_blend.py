"""The approach ends in the moving descent: it hands over on the descent's path with the tool
moving down, the descent's last part meets the object at the projected pick time, the plan
stays within limits and continuous, and it is shorter than stopping above the object."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_robots.limits import plan_limit_violation
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.motions import descent_entry, tracking_path
from raapwaste_scheduler.records import ManipulationPlan
from raapwaste_scheduler.scheduler import Scheduler
from tests.raapwaste_scheduler.scheduler_scenes import REAL_ROBOTS, first_plan, scheduler


def _first_plan(name: str, descent_blend: float) -> tuple[ManipulationPlan, Scheduler]:
    sched = scheduler(name, rule='spt', descent_blend_fraction=descent_blend)
    return first_plan(sched), sched


@pytest.mark.parametrize('name', REAL_ROBOTS)
def test_a_blended_descent_hands_over_moving_down_and_meets_the_object_on_time(
        name: str) -> None:
    blended, sched = _first_plan(name, 0.5)
    at_rest, _ = _first_plan(name, 0.0)
    robot, c = sched.robot, sched.config
    by_name = {s.name: s for s in blended.segments}
    end = by_name['approach'].trajectory.points[-1]
    first = by_name['tracking'].trajectory.points[0]
    np.testing.assert_allclose(first.positions, end.positions, atol=1e-9)
    np.testing.assert_allclose(first.velocities, end.velocities, atol=1e-6)
    q, qd = np.array(end.positions), np.array(end.velocities)
    dt = 1e-4
    tool_vz = (robot.fk(q + qd * dt)[2, 3] - robot.fk(q)[2, 3]) / dt
    # smoothstep5's slope half-way is 15/8: the descent's speed there, down
    assert tool_vz == pytest.approx(-c.approach_height_m * 1.875 / c.descent_duration_s,
                                    rel=0.05)
    contact = by_name['tracking']
    q_contact = np.array(contact.trajectory.points[-1].positions)
    # half-way in time is half-way down: the pre-grasp is half the approach height up
    assert robot.fk(q)[2, 3] - robot.fk(q_contact)[2, 3] == pytest.approx(
        0.5 * c.approach_height_m, abs=1e-4)
    t_contact = blended.start_time_s + contact.t_offset_s + contact.trajectory.duration_s
    assert t_contact == pytest.approx(blended.t_pick_s, abs=1e-9)
    assert plan_limit_violation(blended, robot.joint_names, robot.limits) is None

    def motion(plan: ManipulationPlan) -> float:
        return sum(s.trajectory.duration_s for s in plan.segments)

    assert motion(blended) < motion(at_rest)


def test_without_blending_the_descent_starts_at_its_top_at_rest_but_for_the_belt() -> None:
    c = SchedulerConfig()
    entry = descent_entry(c)
    assert (entry.lead_s, entry.dx_m, entry.dz_m) == (
        c.descent_duration_s, -c.belt_speed_mps * c.descent_duration_s, c.approach_height_m)
    t_s, dx, dz = tracking_path(c, 0.15)
    assert (dx[0], dz[0]) == (entry.dx_m, entry.dz_m)
    assert dz[1] - dz[0] > -1e-4  # at rest at the top: a cubic start
    blended = descent_entry(c.replace(descent_blend_fraction=0.5))
    assert blended.lead_s == pytest.approx(0.5 * c.descent_duration_s)
    assert blended.dz_m == pytest.approx(0.5 * c.approach_height_m)
    t_b, dx_b, dz_b = tracking_path(c.replace(descent_blend_fraction=0.5), 0.15)
    assert t_b[-1] == pytest.approx(t_s[-1] - 0.5 * c.descent_duration_s)
    assert (dx_b[0], dz_b[0]) == pytest.approx((blended.dx_m, blended.dz_m))
    assert dz_b[1] - dz_b[0] < -1e-3  # moving down from the first sample
    assert (dx_b[-1], dz_b[-1]) == pytest.approx((dx[-1], dz[-1]))  # the same tracking


def test_a_descent_blend_out_of_range_is_refused_by_name() -> None:
    with pytest.raises(Exception, match='descent_blend_fraction'):
        SchedulerConfig(descent_blend_fraction=1.0)
