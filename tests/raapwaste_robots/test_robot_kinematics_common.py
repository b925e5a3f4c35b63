"""Properties every robot model must have: FK∘IK round trip, limits, bad input, continuity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_robots import RobotError, RobotModel, UnreachableReason, load_robot
from raapwaste_robots.transforms import make_transform, pose_error

ROBOTS = ('ur5e', 'delta', 'gantry')
N_POSES = 1200


@pytest.fixture(scope='module', params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> RobotModel:
    return load_robot(request.param)


def reachable_poses(robot: RobotModel, count: int, seed: int = 7) -> list[np.ndarray]:
    """Tool poses of random joint states within limits that the model can assemble and reach."""
    rng = np.random.default_rng(seed)
    poses: list[np.ndarray] = []
    while len(poses) < count:
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        try:
            pose = robot.fk(q)
        except RobotError:
            continue  # a delta's arms may not close at random angles
        if robot.ik(pose).reachable:
            poses.append(pose)
    return poses


def test_fk_of_every_ik_solution_reproduces_the_pose_within_limits(robot: RobotModel) -> None:
    worst_pos, worst_rot = 0.0, 0.0
    for pose in reachable_poses(robot, N_POSES):
        result = robot.ik(pose)
        assert result.reason is None
        for q in result.solutions:
            assert robot.limits.within(q)
            pos, rot = pose_error(robot.fk(q), pose)
            worst_pos, worst_rot = max(worst_pos, pos), max(worst_rot, rot)
    assert worst_pos < 1e-6
    assert worst_rot < 1e-6


def test_ik_finds_the_joint_state_the_pose_came_from(robot: RobotModel) -> None:
    rng = np.random.default_rng(3)
    found = tried = 0
    while tried < 300:
        q = rng.uniform(robot.limits.lower, robot.limits.upper)
        try:
            pose = robot.fk(q)
        except RobotError:
            continue
        result = robot.ik(pose)
        if not result.reachable:
            continue  # e.g. a delta joint state outside the rated working cylinder
        tried += 1
        nearest = robot.nearest_ik(pose, q).solutions[0]
        found += bool(np.max(np.abs(nearest - q)) < 1e-6)
    assert found == tried


@pytest.mark.parametrize('bad', [np.nan, np.inf])
def test_non_finite_pose_is_invalid_pose(robot: RobotModel, bad: float) -> None:
    pose = robot.fk(robot.home)
    pose[1, 3] = bad
    result = robot.ik(pose)
    assert not result.reachable
    assert result.reason is UnreachableReason.INVALID_POSE
    assert robot.nearest_ik(pose, robot.home).reason is UnreachableReason.INVALID_POSE
    assert robot.workspace(pose).reason is UnreachableReason.INVALID_POSE


@pytest.mark.parametrize('pose', [np.eye(3), np.zeros((4, 4)), 'pose', None])
def test_malformed_pose_is_invalid_pose(robot: RobotModel, pose: object) -> None:
    assert robot.ik(pose).reason is UnreachableReason.INVALID_POSE  # type: ignore[arg-type]


def test_nan_reference_is_reported(robot: RobotModel) -> None:
    result = robot.nearest_ik(robot.fk(robot.home), np.full(len(robot.joint_names), np.nan))
    assert result.reason is UnreachableReason.INVALID_POSE


def test_far_pose_is_unreachable_with_a_reason_and_no_solution(robot: RobotModel) -> None:
    far = make_transform((5.0, 5.0, 3.0), (math.pi, 0.0, 0.0))
    result = robot.ik(far)
    assert result.solutions == ()
    assert result.reason is UnreachableReason.OUTSIDE_ENVELOPE
    assert result.detail
    assert not robot.workspace(far).inside


def test_nearest_solution_is_continuous_along_a_straight_path(robot: RobotModel) -> None:
    start = robot.fk(robot.home)
    q_prev = robot.home
    for step in range(200):
        pose = start.copy()
        pose[0, 3] += 0.002 * step  # 40 cm along the belt in 2 mm steps
        pose[:3, :3] = pose[:3, :3] @ make_transform((0, 0, 0), (0, 0, 0.005 * step))[:3, :3]
        result = robot.nearest_ik(pose, q_prev)
        assert result.reachable, result.detail
        q = result.solutions[0]
        assert np.max(np.abs(q - q_prev)) < 0.05  # no branch jump
        q_prev = q


def test_home_and_place_configurations_are_within_limits(robot: RobotModel) -> None:
    assert robot.limits.within(robot.home)
    assert robot.place_configurations
    for q in robot.place_configurations.values():
        assert robot.limits.within(q)


def test_tool_points_down_at_home(robot: RobotModel) -> None:
    assert robot.fk(robot.home)[2, 2] == pytest.approx(-1.0, abs=1e-3)
    assert robot.workspace(robot.fk(robot.home)).inside
