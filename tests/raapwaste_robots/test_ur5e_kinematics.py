"""UR5e: URDF agrees with DH (pinocchio), 8 IK branches, singularities without NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_robots import UnreachableReason, load_robot
from raapwaste_robots.transforms import make_transform, pose_error
from raapwaste_robots.ur5e import UR5eModel

pin = pytest.importorskip('pinocchio')


@pytest.fixture(scope='module')
def ur5e() -> UR5eModel:
    model = load_robot('ur5e')
    assert isinstance(model, UR5eModel)
    return model


def test_urdf_tool0_matches_dh_forward_kinematics(ur5e: UR5eModel) -> None:
    model = pin.buildModelFromUrdf(str(ur5e.urdf_path))
    data = model.createData()
    frame = model.getFrameId('tool0')
    assert tuple(model.names)[1:] == ur5e.joint_names
    rng = np.random.default_rng(0)
    for _ in range(500):
        q = rng.uniform(ur5e.limits.lower, ur5e.limits.upper)
        pin.framesForwardKinematics(model, data, q)
        assert np.max(np.abs(data.oMf[frame].homogeneous - ur5e.flange_in_base(q))) < 1e-9


def test_urdf_names_masses_as_universal_robots(ur5e: UR5eModel) -> None:
    model = pin.buildModelFromUrdf(str(ur5e.urdf_path))
    frames = {model.frames[i].name for i in range(model.nframes)}
    for link in ('base_link', 'shoulder_link', 'upper_arm_link', 'forearm_link',
                 'wrist_1_link', 'wrist_2_link', 'wrist_3_link', 'flange', 'tool0'):
        assert link in frames
    masses = [model.inertias[i].mass for i in range(1, model.njoints)]
    assert masses == pytest.approx([3.761, 8.058, 2.846, 1.37, 1.3, 0.365])


def test_generic_pose_has_eight_distinct_solutions(ur5e: UR5eModel) -> None:
    pose = ur5e.fk(np.array([0.3, -1.2, 1.4, -1.7, -1.5, 0.4]))
    solutions = ur5e.ik(pose).solutions
    assert len(solutions) == 8
    assert len({tuple(np.round(s, 6)) for s in solutions}) == 8


@pytest.mark.parametrize('q5', [0.0, math.pi, 1e-12, -1e-9])
def test_wrist_singularity_gives_finite_exact_solutions(ur5e: UR5eModel, q5: float) -> None:
    q = np.array([0.2, -1.3, 1.2, -0.8, q5, 0.7])
    pose = ur5e.fk(q)
    for result in (ur5e.ik(pose), ur5e.nearest_ik(pose, q)):
        assert result.reachable
        for sol in result.solutions:
            assert np.all(np.isfinite(sol))
            pos, rot = pose_error(ur5e.fk(sol), pose)
            assert pos < 1e-6 and rot < 1e-6


def test_wrist_singularity_nearest_keeps_the_reference_wrist(ur5e: UR5eModel) -> None:
    q = np.array([0.2, -1.3, 1.2, -0.8, 0.0, 0.7])
    best = ur5e.nearest_ik(ur5e.fk(q), q).solutions[0]
    assert np.max(np.abs(best - q)) < 1e-6


@pytest.mark.parametrize('q', [
    [0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0],   # arm straight up: elbow singular
    [0.5, -0.3, 0.0, 0.2, 0.9, -0.4],                    # elbow straight
])
def test_elbow_and_shoulder_singular_poses_stay_finite(ur5e: UR5eModel, q: list[float]) -> None:
    pose = ur5e.fk(np.array(q))
    result = ur5e.ik(pose)
    assert result.reachable
    for sol in result.solutions:
        assert np.all(np.isfinite(sol))
        pos, rot = pose_error(ur5e.fk(sol), pose)
        assert pos < 1e-6 and rot < 1e-6


def test_wrist_centre_on_the_base_axis_is_unreachable_not_nan(ur5e: UR5eModel) -> None:
    base_T_flange = make_transform((0.0, 0.0, 0.5), (math.pi, 0.0, 0.0))
    pose = ur5e.conveyor_T_base @ base_T_flange @ np.linalg.inv(ur5e.gripper.flange_T_tcp)
    result = ur5e.ik(pose)
    assert result.reason is UnreachableReason.OUTSIDE_ENVELOPE


def test_workspace_reaches_belt_centre_and_bins_and_rejects_tilt(ur5e: UR5eModel) -> None:
    down = make_transform((0.0, 0.0, 0.05), (math.pi, 0.0, 0.0))
    assert ur5e.workspace(down).inside
    tilted = make_transform((0.0, 0.0, 0.05), (math.pi / 2, 0.0, 0.0))
    check = ur5e.workspace(tilted)
    assert check.reason is UnreachableReason.ORIENTATION_NOT_ALLOWED
    assert ur5e.ik(tilted).reachable  # ik itself takes any orientation


def test_reach_limit_is_reported(ur5e: UR5eModel) -> None:
    pose = make_transform((0.0, 0.6, 0.05), (math.pi, 0.0, 0.0))  # 1.05 m from the base
    assert ur5e.workspace(pose).reason is UnreachableReason.OUTSIDE_ENVELOPE
    assert ur5e.ik(pose).reason is UnreachableReason.OUTSIDE_ENVELOPE
