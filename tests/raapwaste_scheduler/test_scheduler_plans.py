"""Plans of the pure library on every robot: the tool meets the moving object, tracks it at
belt speed, and no plan breaks a limit or collides."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_robots.plans import GripperAction
from raapwaste_scheduler.assembly import plan_violation, segment_samples
from raapwaste_scheduler.records import (
    GraspCandidate,
    ManipulationPlan,
    SegmentName,
)
from raapwaste_scheduler.rules import RULES
from raapwaste_scheduler.scheduler import Scheduler
from tests.raapwaste_scheduler.scheduler_scenes import (
    available,
    grasp,
    reach_x_m,
    robot_and_world,
    scheduler,
)

ROBOTS = available()


def _plan(name: str, rule: str = 'spt') -> tuple[ManipulationPlan, Scheduler,
                                                  dict[int, GraspCandidate]]:
    """A plan among three objects near the robot's home tool position."""
    sched = scheduler(name, rule=rule)
    x = reach_x_m(sched.robot)
    cands = {i: grasp(i, x + dx, dy, material=mat) for i, (dx, dy, mat) in enumerate(
        ((-0.2, 0.0, 'stone'), (0.0, 0.05, 'wood'), (-0.4, -0.05, 'plastic')))}
    for cand in cands.values():
        sched.push(cand)
    plan = sched.decide(sched.robot.home, 0.0)
    assert isinstance(plan, ManipulationPlan), plan
    return plan, sched, cands


@pytest.mark.parametrize('name', ROBOTS)
def test_tool_meets_the_moving_object_within_2_mm(name: str) -> None:
    plan, sched, cands = _plan(name)
    segment = plan.segment(SegmentName.TRACKING)
    assert segment is not None
    assert segment.gripper_command_at_end.action is GripperAction.GRASP
    track = segment_samples(segment)
    t_rel = plan.t_pick_s - plan.start_time_s
    assert track.t_s[-1] == pytest.approx(t_rel)  # the gripper closes at contact
    i = int(np.argmin(np.abs(track.t_s - t_rel)))
    assert track.t_s[i] == pytest.approx(t_rel, abs=1e-9)
    cand = cands[plan.object_id]
    tool = sched.robot.fk(track.q[i])
    target = cand.conveyor_T_grasp(plan.t_pick_s, sched.config.belt_speed_mps)
    assert np.linalg.norm(tool[:3, 3] - target[:3, 3]) < 0.002
    assert np.allclose(tool[:3, 2], [0.0, 0.0, -1.0], atol=1e-3)


@pytest.mark.parametrize('name', ROBOTS)
def test_tool_tracks_at_belt_speed_while_the_gripper_closes(name: str) -> None:
    plan, sched, cands = _plan(name)
    tracking, retreat = plan.segment(SegmentName.TRACKING), plan.segment(SegmentName.RETREAT)
    assert tracking is not None and retreat is not None
    assert retreat.gripper_command_at_end.action is GripperAction.NONE
    track, lift = segment_samples(tracking), segment_samples(retreat)
    assert track.t_s[-1] == pytest.approx(plan.t_pick_s - plan.start_time_s)  # ends at contact
    assert lift.t_s[0] == pytest.approx(track.t_s[-1], abs=1e-12)
    v = sched.config.belt_speed_mps
    pos = np.array([sched.robot.fk(q)[:3, 3] for q in np.concatenate([track.q, lift.q])])
    t_s = np.concatenate([track.t_s, lift.t_s])
    keep = np.r_[True, np.diff(t_s) > 0]  # the contact sample is in both segments
    pos, t_s = pos[keep], t_s[keep]
    vel = np.diff(pos, axis=0) / np.diff(t_s)[:, None]
    t_contact = track.t_s[-1]
    descent = t_s[1:] <= t_contact + 1e-9
    assert np.allclose(vel[descent, 0], v, atol=2e-3)  # along the belt during the descent
    hold = (t_s[1:] > t_contact + 1e-9) & (t_s[1:] <= t_contact + sched.pipeline.hold_s + 1e-9)
    assert hold.sum() >= 2  # the gripper closes while the tool follows the object
    assert np.allclose(vel[hold], [v, 0.0, 0.0], atol=2e-3)


@pytest.mark.parametrize('name', ROBOTS)
def test_gripper_commands_fall_on_segment_ends(name: str) -> None:
    plan, sched, _ = _plan(name)
    commands = [(s.name, s.gripper_command_at_end.action) for s in plan.segments
                if s.gripper_command_at_end.action is not GripperAction.NONE]
    assert commands == [(SegmentName.TRACKING, GripperAction.GRASP),
                        (SegmentName.PLACE_APPROACH, GripperAction.RELEASE)]
    place_retreat = plan.segment(SegmentName.PLACE_RETREAT)
    assert place_retreat is not None  # the dwell while the gripper opens comes first
    release = segment_samples(place_retreat)
    dwell = release.t_s <= release.t_s[0] + sched.pipeline.release_s + 1e-9
    assert np.allclose(release.q[dwell], release.q[0])


@pytest.mark.parametrize('rule', sorted(RULES))
@pytest.mark.parametrize('name', ROBOTS)
def test_no_plan_breaks_a_limit_or_collides(name: str, rule: str) -> None:
    plan, sched, _ = _plan(name, rule)
    robot, world = robot_and_world(name)  # type: ignore[misc]
    assert plan_violation(plan, robot, world, sched.config.collision_dt_s) is None
    assert plan.rule == rule and plan.start_time_s >= plan.t_request_s
    assert plan.duration_s == pytest.approx(plan.end_time_s - plan.t_request_s)
    names = [s.name for s in plan.segments]
    assert names == [SegmentName.APPROACH, SegmentName.TRACKING, SegmentName.RETREAT,
                     SegmentName.PRE_PLACE, SegmentName.PLACE_APPROACH,
                     SegmentName.PLACE_RETREAT]
    assert np.allclose(plan.segments[0].trajectory.points[0].positions, robot.home)


@pytest.mark.parametrize('name', ROBOTS)
def test_planning_continues_from_the_end_of_the_current_plan(name: str) -> None:
    plan, sched, cands = _plan(name)
    v = sched.config.belt_speed_mps  # a new object, near home when the plan ends
    sched.push(grasp(9, reach_x_m(sched.robot) - 0.3 - v * plan.end_time_s, 0.02))
    nxt = sched.decide(plan.end_positions, plan.end_time_s)
    assert isinstance(nxt, ManipulationPlan), nxt
    assert nxt.object_id != plan.object_id and nxt.start_time_s >= plan.end_time_s
    assert np.allclose(nxt.segments[0].trajectory.points[0].positions, plan.end_positions)


def test_a_released_object_is_planned_again_and_a_claimed_one_is_not() -> None:
    plan, sched, _ = _plan('delta')
    again = sched.decide(sched.robot.home, 0.0)
    assert isinstance(again, ManipulationPlan) and again.object_id != plan.object_id
    assert sched.release([plan.object_id, 99]) == 1 and sched.released == 1
    third = sched.decide(sched.robot.home, 0.0)
    assert isinstance(third, ManipulationPlan) and third.object_id == plan.object_id
