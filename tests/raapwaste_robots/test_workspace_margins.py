"""The optional vectorised ``workspace_margins``: its sign is the scalar workspace test's
wherever it is sure, on poses inside, outside and tilted; not-rigid poses are left to the
scalar test (NaN); a robot without it says so with None."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from raapwaste_robots import RobotModel, load_robot
from raapwaste_robots.base import BaseRobotModel
from raapwaste_robots.transforms import make_transform

ROBOTS = ('ur5e', 'delta', 'gantry')


@pytest.fixture(scope='module', params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> RobotModel:
    return load_robot(request.param)


def _poses(robot: RobotModel, count: int, seed: int) -> np.ndarray:
    """Tool poses pointing down (some slightly tilted, some turned over) around the tool's
    home position, from well inside the workspace to well outside."""
    rng = np.random.default_rng(seed)
    home = robot.fk(robot.home)[:3, 3]
    out = []
    for i in range(count):
        xyz = home + rng.uniform(-1.0, 1.0, 3)
        xyz[2] = rng.uniform(-0.1, 1.0)
        pose = make_transform(xyz, (np.pi, 0.0, rng.uniform(-4.0, 4.0)))
        if i % 4 == 0:  # tilted a little: some within a robot's tolerance, some beyond
            tilt = Rotation.from_rotvec(rng.normal(size=3) * rng.choice([0.01, 0.1]))
            pose[:3, :3] = tilt.as_matrix() @ pose[:3, :3]
        elif i % 9 == 0:
            pose[:3, :3] = np.diag([1.0, -1.0, -1.0]) @ pose[:3, :3]  # tool pointing up
        out.append(pose)
    return np.array(out)


def test_the_margin_has_the_scalar_tests_sign_wherever_it_is_sure(robot: RobotModel) -> None:
    poses = _poses(robot, 1500, seed=5)
    margins = robot.workspace_margins(poses)  # type: ignore[attr-defined]
    assert margins is not None and margins.shape == (len(poses),)
    inside = np.array([robot.workspace(pose).inside for pose in poses])
    sure = np.abs(margins) > 1e-9
    assert sure.mean() > 0.99
    assert np.array_equal(margins[sure] > 0.0, inside[sure])
    assert 0.05 < inside.mean() < 0.95, 'the poses must cover both sides of the boundary'


def test_poses_that_are_not_rigid_are_left_to_the_scalar_test(robot: RobotModel) -> None:
    good = robot.fk(robot.home)
    sheared = good.copy()
    sheared[0, 0] += 1e-3
    mirrored = good @ np.diag([-1.0, 1.0, 1.0, 1.0])
    last_row = good.copy()
    last_row[3, 0] = 0.5
    poses = np.array([good, sheared, mirrored, last_row, np.full((4, 4), np.nan)])
    margins = robot.workspace_margins(poses)  # type: ignore[attr-defined]
    assert margins[0] > 1e-9  # home is inside
    assert np.isnan(margins[1:]).all()


def test_the_default_is_none() -> None:
    assert BaseRobotModel.workspace_margins(load_robot('gantry'), np.eye(4)[None]) is None
