"""Plans of the pure library on every robot: the tool meets the moving object, tracks it at
belt speed, and no plan breaks a limit or collides."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_scheduler.assembly import plan_violation
from raapwaste_scheduler.records import (
    GraspCandidate,
    GripperAction,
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
    track = plan.segment(SegmentName.TRACKING)
    assert track is not None and track.gripper is not None
    t_rel = plan.t_pick_s - plan.t_start_s
    assert track.gripper.t_s == pytest.approx(t_rel)  # gripper closes at contact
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
    track, lift = plan.segment(SegmentName.TRACKING), plan.segment(SegmentName.RETREAT)
    assert track is not None and lift is not None
    assert track.t_s[-1] == pytest.approx(plan.t_pick_s - plan.t_start_s)  # ends at contact
    assert lift.t_s[0] == track.t_s[-1] and lift.gripper is None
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
    commands = [(s.name, s.gripper.action) for s in plan.segments if s.gripper is not None]
    assert commands == [(SegmentName.TRACKING, GripperAction.CLOSE),
                        (SegmentName.PLACE_APPROACH, GripperAction.OPEN)]
    for seg in plan.segments:
        if seg.gripper is not None:
            assert seg.gripper.t_s == pytest.approx(float(seg.t_s[-1]))
    release = plan.segment(SegmentName.PLACE_RETREAT)
    assert release is not None  # the dwell while the gripper opens comes first
    dwell = release.t_s <= release.t_s[0] + sched.pipeline.release_s + 1e-9
    assert np.allclose(release.q[dwell], release.q[0])


@pytest.mark.parametrize('rule', sorted(RULES))
@pytest.mark.parametrize('name', ROBOTS)
def test_no_plan_breaks_a_limit_or_collides(name: str, rule: str) -> None:
    plan, sched, _ = _plan(name, rule)
    robot, world = robot_and_world(name)  # type: ignore[misc]
    assert plan_violation(plan, robot, world, sched.config.collision_dt_s) is None
    assert plan.rule == rule and plan.t_start_s >= plan.t_request_s
    assert plan.duration_s == pytest.approx(plan.t_end_s - plan.t_request_s)
    names = [s.name for s in plan.segments]
    assert names == [SegmentName.APPROACH, SegmentName.TRACKING, SegmentName.RETREAT,
                     SegmentName.PRE_PLACE, SegmentName.PLACE_APPROACH,
                     SegmentName.PLACE_RETREAT]
    assert np.allclose(plan.segments[0].q[0], robot.home)


@pytest.mark.parametrize('name', ROBOTS)
def test_planning_continues_from_the_end_of_the_current_plan(name: str) -> None:
    plan, sched, cands = _plan(name)
    v = sched.config.belt_speed_mps  # a new object, near home when the plan ends
    sched.push(grasp(9, reach_x_m(sched.robot) - 0.3 - v * plan.t_end_s, 0.02))
    nxt = sched.decide(plan.q_end, plan.t_end_s)
    assert isinstance(nxt, ManipulationPlan), nxt
    assert nxt.object_id != plan.object_id and nxt.t_start_s >= plan.t_end_s
    assert np.allclose(nxt.segments[0].q[0], plan.q_end)
