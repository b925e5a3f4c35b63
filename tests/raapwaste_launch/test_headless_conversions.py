"""The headless hand-overs equal the graph's message round trips (same semantics, no DDS)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

pytest.importorskip('raapwaste_msgs')

from raapwaste_launch import inprocess  # noqa: E402
from raapwaste_perception import grasp as pg  # noqa: E402
from raapwaste_robots.materials import Material  # noqa: E402
from raapwaste_robots.plans import (  # noqa: E402
    GripperAction,
    GripperCommand,
    Plan,
    Trajectory,
    TrajectoryPoint,
)
from raapwaste_scheduler.records import GraspCandidate, GripperKind, ManipulationPlan  # noqa
from raapwaste_sim import gripper as sg  # noqa: E402


@functools.cache
def delta_plan() -> ManipulationPlan:
    """A real plan of the delta robot for one object upstream of its reach."""
    from raapwaste_robots.collision import CollisionWorld
    from raapwaste_robots.loader import load_cell, load_robot
    from raapwaste_scheduler.scheduler import Scheduler

    robot = load_robot('delta', 'vacuum')
    scheduler = Scheduler(robot, CollisionWorld(load_cell(), robot))
    x_home = float(robot.fk(robot.home)[0, 3])
    for dx in (-0.6, -0.4, -0.2, 0.0):
        scheduler.push(GraspCandidate(7, 'stone', GripperKind.VACUUM, x_home + dx, 0.0, 0.02,
                                      0.0, 0.0))
        plan = scheduler.decide(robot.home, 0.0)
        if isinstance(plan, ManipulationPlan):
            return plan
    raise AssertionError('the delta found no plan for an object 0-0.6 m upstream of its home')


def assert_plans_agree(direct: Plan, via_msg: Plan) -> None:
    """The same plan, up to the messages' rounding of times to nanoseconds."""
    assert direct.object_id == via_msg.object_id
    assert direct.start_time_s == pytest.approx(via_msg.start_time_s, abs=1e-8)
    assert direct.initial_gripper_command == via_msg.initial_gripper_command
    assert len(direct.segments) == len(via_msg.segments)
    for a, b in zip(direct.segments, via_msg.segments, strict=True):
        assert (a.name, a.gripper_command_at_end) == (b.name, b.gripper_command_at_end)
        assert a.t_offset_s == pytest.approx(b.t_offset_s, abs=1e-8)
        assert a.trajectory.joint_names == b.trajectory.joint_names
        assert a.trajectory.start_time_s == pytest.approx(b.trajectory.start_time_s, abs=1e-8)
        for p, q in zip(a.trajectory.points, b.trajectory.points, strict=True):
            assert p.time_from_start_s == pytest.approx(q.time_from_start_s, abs=1e-8)
            np.testing.assert_allclose(p.positions, q.positions)
            np.testing.assert_allclose(p.velocities, q.velocities)
            np.testing.assert_allclose(p.accelerations, q.accelerations)


def test_the_executor_takes_the_scheduler_plan_as_plan_msg_then_plan_from_msg() -> None:
    from raapwaste_executor.conversions import plan_from_msg
    from raapwaste_scheduler.conversions import plan_msg

    plan = delta_plan()
    assert_plans_agree(plan, plan_from_msg(plan_msg(plan, 0.0)))


def test_single_segment_plan_equals_the_trees_message_then_plan_from_msg() -> None:
    from raapwaste_bt.conversions import single_segment_plan
    from raapwaste_executor.conversions import plan_from_msg

    trajectory = delta_plan().segments[0].trajectory
    points = tuple(TrajectoryPoint(p.time_from_start_s, p.positions, p.velocities)
                   for p in trajectory.points)  # the way home carries no accelerations
    home = Trajectory(trajectory.joint_names, points)
    assert_plans_agree(inprocess.single_segment_plan('home', home, 3.5),
                       plan_from_msg(single_segment_plan('home', home, 3.5)))


def test_controller_goals_equal_the_forwarded_segment_messages() -> None:
    from raapwaste_msgs.action import FollowJointTrajectory
    from raapwaste_scheduler.conversions import plan_msg
    from raapwaste_sim.conversions import trajectory_goal_from_msg

    plan = delta_plan()
    msg = plan_msg(plan, 0.0)
    assert msg.material == plan.material == 'stone'  # the candidate's, carried by the plan
    for segment, segment_msg in zip(plan.segments, msg.segments, strict=True):
        goal = inprocess.controller_goal(segment)
        expected = trajectory_goal_from_msg(FollowJointTrajectory.Goal(
            trajectory=segment_msg.trajectory))
        assert goal.joint_names == expected.joint_names
        assert goal.start_time_s == pytest.approx(expected.start_time_s, abs=1e-8)
        for p, q in zip(goal.points, expected.points, strict=True):
            assert p.time_from_start_s == pytest.approx(q.time_from_start_s, abs=1e-8)
            np.testing.assert_allclose(p.positions, q.positions)
            np.testing.assert_allclose(p.velocities, q.velocities)
            np.testing.assert_allclose(p.accelerations, q.accelerations)


def test_ticket_equals_the_trees_ticket_from_plan() -> None:
    from raapwaste_bt.conversions import ticket_from_plan
    from raapwaste_scheduler.conversions import plan_msg

    plan = delta_plan()
    expected = ticket_from_plan(plan_msg(plan, 0.0))
    got = inprocess.ticket(plan)
    assert got.object_id == expected.object_id
    assert got.start_time_s == pytest.approx(expected.start_time_s, abs=1e-8)
    assert got.end_time_s == pytest.approx(expected.end_time_s, abs=1e-8)
    assert got.end_state.names == expected.end_state.names
    np.testing.assert_allclose(got.end_state.positions, expected.end_state.positions)
    assert got.grasp_time_s == pytest.approx(expected.grasp_time_s, abs=1e-8)
    assert plan.start_time_s < got.grasp_time_s < plan.end_time_s


@pytest.mark.parametrize('command', [
    GripperCommand(GripperAction.NONE),
    GripperCommand(GripperAction.GRASP, 0.0, -50_000.0),
    GripperCommand(GripperAction.GRASP, 0.0, 0.0),
    GripperCommand(GripperAction.RELEASE, 0.0, 0.0),
    GripperCommand(GripperAction.PREPARE, 0.04, 0.0),
    GripperCommand(GripperAction.RELEASE, 0.08, 0.0),
])
@pytest.mark.parametrize('kind', [sg.GripperKind.VACUUM, sg.GripperKind.FINGER])
def test_sim_gripper_command_equals_the_service_round_trip(command: GripperCommand,
                                                           kind: sg.GripperKind) -> None:
    from raapwaste_executor.conversions import gripper_command_to_msg
    from raapwaste_sim.conversions import gripper_command_from_msg

    expected = gripper_command_from_msg(gripper_command_to_msg(command), kind, -50_000.0)
    assert inprocess.sim_gripper_command(command, kind, -50_000.0) == expected


@pytest.mark.parametrize('gripper, yaw', [(pg.GripperKind.VACUUM, 0.0),
                                          (pg.GripperKind.FINGER, 1.2),
                                          (pg.GripperKind.FINGER, -1.5)])
def test_scheduler_grasp_equals_the_grasp_message_round_trip(gripper: pg.GripperKind,
                                                             yaw: float) -> None:
    from raapwaste_perception.conversions import grasp_to_msg
    from raapwaste_scheduler.conversions import grasp_from_msg

    candidate = pg.GraspCandidate(3, Material.WOOD, gripper, (-0.4, 0.05, 0.02), yaw,
                                  12.25, 0.05 if gripper is pg.GripperKind.FINGER else 0.0,
                                  'bin_wood', 0.1, 0.05)
    expected = grasp_from_msg(grasp_to_msg(candidate, (0.35, 0.0)))
    got = inprocess.scheduler_grasp(candidate)
    assert not isinstance(expected, str)
    assert got.yaw_rad == pytest.approx(expected.yaw_rad, abs=1e-9)
    assert (got.object_id, got.material, got.gripper_kind, got.target_bin) == (
        expected.object_id, expected.material, expected.gripper_kind, expected.target_bin)
    for name in ('x_m', 'y_m', 'z_m', 't_detect_s', 'opening_m'):
        assert getattr(got, name) == pytest.approx(getattr(expected, name), abs=1e-8)
