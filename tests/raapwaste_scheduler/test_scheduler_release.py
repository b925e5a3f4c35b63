"""Release in passing: the ballistic model, and plans that let go while the transfer moves."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_robots.model import CellDescription
from raapwaste_robots.plans import GripperAction
from raapwaste_scheduler.assembly import plan_violation, segment_samples
from raapwaste_scheduler.motions import PlaceMotion
from raapwaste_scheduler.records import ManipulationPlan, SegmentName
from raapwaste_scheduler.release import (
    GRAVITY_MPS2,
    Opening,
    landing_offset_m,
    lands_inside,
    tcp_state,
)
from raapwaste_scheduler.trajectory import JointSamples, concatenate
from tests.raapwaste_scheduler.scheduler_scenes import (
    REAL_ROBOTS,
    grasp,
    reach_x_m,
    robot_and_world,
    scheduler,
)

RIM = np.eye(4)
RIM[:3, 3] = (0.2, -0.5, -0.1)
CELL = CellDescription(belt_length_m=10.0, belt_width_m=0.6, belt_speed_mps=0.35,
                       bins={'b': RIM}, bin_sizes_m={'b': np.array([0.3, 0.3, 0.4])},
                       bin_walls_m={'b': 0.01})
OPENING = Opening.of(CELL, 'b')


def test_a_piece_at_rest_falls_straight_down_and_a_moving_one_flies_on() -> None:
    above = RIM[:3, 3] + (0.03, -0.02, 0.35)
    assert np.allclose(landing_offset_m(OPENING, above, np.zeros(3), 0.15), (0.03, -0.02))
    assert lands_inside(OPENING, above, np.zeros(3))
    fall_s = np.sqrt(2 * 0.2 / GRAVITY_MPS2)
    offset = landing_offset_m(OPENING, above, np.array([0.5, 0.0, 0.0]), 0.15)
    assert offset == pytest.approx((0.03 + 0.5 * fall_s, -0.02))
    assert not lands_inside(OPENING, above, np.array([0.5, 0.0, 0.0]))
    # rising: it flies longer
    rising = landing_offset_m(OPENING, above, np.array([0.5, 0.0, 0.5]), 0.15)
    assert rising[0] > offset[0]


def test_a_short_piece_falls_longer_and_flies_farther_than_a_tall_one() -> None:
    low = RIM[:3, 3] + (0.0, 0.0, 0.2)
    v = np.array([0.4, 0.0, 0.0])
    assert landing_offset_m(OPENING, low, v, 0.0)[0] > landing_offset_m(OPENING, low, v, 0.15)[0]
    assert lands_inside(OPENING, low, v, (0.15,))  # a tall piece drops in
    assert not lands_inside(OPENING, low, v)  # a flat one, hanging at the cup, overshoots


def test_a_piece_hanging_below_the_rim_never_lands_inside() -> None:
    low = RIM[:3, 3] + (0.0, 0.0, 0.1)
    assert landing_offset_m(OPENING, low, np.zeros(3), 0.15) is None
    assert not lands_inside(OPENING, low, np.zeros(3))


def _from_zero(samples: JointSamples) -> JointSamples:
    return JointSamples(samples.t_s - samples.t_s[0], samples.q, samples.qd, samples.qdd)


def _plans(name: str, in_passing: bool) -> tuple[ManipulationPlan, object]:
    sched = scheduler(name, rule='spt', retreat_blend_fraction=0.5, place_drop_height_m=0.0,
                      release_in_passing=in_passing)
    sched.push(grasp(1, reach_x_m(sched.robot) - 0.6, 0.05))
    plan = sched.decide(sched.robot.home, 0.0)
    assert isinstance(plan, ManipulationPlan), plan
    return plan, sched


@pytest.mark.parametrize('name', REAL_ROBOTS)
def test_a_plan_lets_go_during_the_transfer_where_the_piece_still_lands_in_the_bin(
        name: str) -> None:
    plan, sched = _plans(name, True)
    at_rest, _ = _plans(name, False)
    robot, world = robot_and_world(name)
    assert plan_violation(plan, robot, world, sched.config.collision_dt_s) is None
    names = [s.name for s in plan.segments]
    assert names == [SegmentName.APPROACH, SegmentName.TRACKING, SegmentName.RETREAT,
                     SegmentName.PRE_PLACE, SegmentName.PLACE_RETREAT]
    pre, tail = plan.segments[3], plan.segments[4]
    assert pre.gripper_command_at_end.action is GripperAction.RELEASE
    # the release comes while the arm still moves, and the plan is shorter for it, by at
    # most the dwell a release at rest has
    assert max(map(abs, tail.trajectory.points[0].velocities)) > 1e-3
    release_s = sched.pipeline.release_s
    assert at_rest.duration_s - release_s - 1e-9 <= plan.duration_s < at_rest.duration_s
    # every instant the piece may leave the gripper, it lands whole in its bin
    transfer = concatenate([_from_zero(segment_samples(pre)), _from_zero(segment_samples(tail))])
    from raapwaste_robots.loader import load_cell

    opening = Opening.of(load_cell(), plan.target_bin)
    t_cmd = pre.trajectory.duration_s
    tol = sched.config.release_timing_tolerance_s
    for after in np.linspace(robot.gripper.letting_go_s[0] - tol,
                             robot.gripper.letting_go_s[1] + tol, 9):
        position, velocity = tcp_state(robot, transfer, t_cmd + after)
        assert lands_inside(opening, position, velocity), (after, position, velocity)


def test_without_a_cell_every_release_is_at_rest() -> None:
    sched = scheduler('fake', rule='spt', place_drop_height_m=0.0, release_in_passing=True)
    place = sched.pipeline.place(next(iter(sched.robot.place_configurations)))
    assert isinstance(place, PlaceMotion) and not place.in_passing
