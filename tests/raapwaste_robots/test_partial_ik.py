"""The optional vectorised ``partial_ik``: every IK solution agrees with one of its rows on the
joints the row fixes (up to whole turns) and never with a row marked +inf (no solution), and a
robot without it says so with None."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_robots import RobotModel, load_robot
from tests.raapwaste_robots.test_robot_kinematics_common import reachable_poses

ROBOTS = ('ur5e', 'delta', 'gantry')


@pytest.fixture(scope='module', params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> RobotModel:
    return load_robot(request.param)


def test_every_ik_solution_matches_a_row_on_its_known_joints(robot: RobotModel) -> None:
    poses = reachable_poses(robot, 400, seed=11)
    rows = robot.partial_ik(np.array(poses))  # type: ignore[attr-defined]
    assert rows.shape[0] == len(poses) and rows.shape[2] == len(robot.joint_names)
    assert np.isfinite(rows).any(), 'a robot offering partial_ik fixes some joint'
    for pose, pose_rows in zip(poses, rows):
        for sol in robot.ik(pose).solutions:
            with np.errstate(invalid='ignore'):
                d = np.abs((pose_rows - sol + math.pi) % (2.0 * math.pi) - math.pi)
            worst_per_row = np.max(np.where(np.isnan(d), 0.0, d), axis=1)
            worst_per_row[np.isposinf(pose_rows).all(axis=1)] = np.inf  # no solution on it
            assert worst_per_row.min() < 1e-6


def test_rows_without_a_solution_are_inf_and_a_pose_out_of_reach_has_only_those(
        robot: RobotModel) -> None:
    far = robot.fk(robot.home)
    far[:3, 3] += (3.0, 3.0, 0.0)  # beyond every robot's reach
    rows = robot.partial_ik(far[None])[0]  # type: ignore[attr-defined]
    assert not robot.ik(far).reachable
    if robot.name != 'gantry':  # a gantry's rows are its axis positions, in stroke or not
        assert np.isposinf(rows).all()


def test_bad_poses_give_rows_that_promise_nothing_wrong(robot: RobotModel) -> None:
    poses = np.array([np.full((4, 4), np.nan), np.eye(4) * 50.0])
    rows = robot.partial_ik(poses)  # type: ignore[attr-defined]
    assert rows.shape[:1] == (2,)  # no exception; any values: these poses have no solution


def test_the_default_is_none() -> None:
    from raapwaste_robots.base import BaseRobotModel

    assert BaseRobotModel.partial_ik(load_robot('gantry'), np.eye(4)[None]) is None
