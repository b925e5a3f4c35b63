"""FANUC M-3iA/6S delta: envelope = the rated cylinder, stand-in mapping, orientation rules."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_robots import UnreachableReason, load_robot
from raapwaste_robots.delta import DeltaModel
from raapwaste_robots.fourdof import down_pose


@pytest.fixture(scope='module')
def delta() -> DeltaModel:
    model = load_robot('delta')
    assert isinstance(model, DeltaModel)
    return model


def flange_pose(delta: DeltaModel, x: float, y: float, z: float, yaw: float = 0.0) -> np.ndarray:
    """conveyor_T_tcp that puts the flange at (x, y, z) in the delta's base frame."""
    return delta.conveyor_T_base @ down_pose(x, y, z, yaw) @ delta.gripper.flange_T_tcp


def test_envelope_is_the_rated_cylinder(delta: DeltaModel) -> None:
    assert 2 * delta.envelope_radius_m == pytest.approx(1.35)
    assert delta.envelope_height_m == pytest.approx(0.5)
    z_top, z_bottom = delta.envelope_z_top_m, delta.envelope_z_top_m - 0.5
    for z in np.linspace(z_bottom, z_top, 11):
        for radius in np.linspace(0.0, 0.675, 10):
            for angle in np.linspace(0.0, 2 * math.pi, 36, endpoint=False):
                pose = flange_pose(delta, radius * math.cos(angle), radius * math.sin(angle), z)
                assert delta.workspace(pose).inside, (z, radius, angle)
                assert delta.ik(pose).reachable


@pytest.mark.parametrize('x, y, dz', [(0.70, 0.0, 0.25), (0.0, -0.69, 0.25), (0.0, 0.0, 0.52),
                                      (0.0, 0.0, -0.02), (0.5, 0.5, 0.1)])
def test_outside_the_cylinder_is_outside_envelope(delta: DeltaModel, x: float, y: float,
                                                 dz: float) -> None:
    pose = flange_pose(delta, x, y, delta.envelope_z_top_m - 0.5 + dz)
    assert not delta.workspace(pose).inside
    result = delta.ik(pose)
    assert result.solutions == ()
    assert result.reason is UnreachableReason.OUTSIDE_ENVELOPE


def kinematically_reachable(delta: DeltaModel, x: float, y: float, z: float) -> bool:
    angles, _ = delta.arm_angles(x, y, z)
    lower, upper = delta.limits.lower, delta.limits.upper
    return bool(angles) and all(lower[i] <= a <= upper[i] for i, a in enumerate(angles))


def test_true_envelope_is_close_to_the_rated_range(delta: DeltaModel) -> None:
    # Beyond the cylinder the arms themselves give out soon: the chosen arms waste little.
    bottom = delta.envelope_z_top_m - 0.5
    assert kinematically_reachable(delta, 0.675, 0.0, bottom)
    assert not kinematically_reachable(delta, 0.8, 0.0, bottom)


def test_tilted_tool_is_orientation_not_allowed(delta: DeltaModel) -> None:
    pose = flange_pose(delta, 0.0, 0.0, delta.envelope_z_top_m - 0.2)
    tilted = pose @ np.array([[1, 0, 0, 0], [0, math.cos(0.2), -math.sin(0.2), 0],
                              [0, math.sin(0.2), math.cos(0.2), 0], [0, 0, 0, 1.0]])
    assert delta.ik(tilted).reason is UnreachableReason.ORIENTATION_NOT_ALLOWED
    assert delta.workspace(tilted).reason is UnreachableReason.ORIENTATION_NOT_ALLOWED


def test_wrist_turn_variants_are_all_reported(delta: DeltaModel) -> None:
    result = delta.ik(flange_pose(delta, 0.1, 0.1, delta.envelope_z_top_m - 0.2, yaw=1.0))
    wrists = sorted(float(q[3]) for q in result.solutions)
    assert wrists == pytest.approx([1.0 - 2 * math.pi, 1.0])


def test_stand_in_chain_places_the_flange_where_the_model_does(delta: DeltaModel) -> None:
    rng = np.random.default_rng(5)
    for _ in range(100):
        q = delta.ik(flange_pose(delta, *rng.uniform(-0.4, 0.4, 2),
                                 delta.envelope_z_top_m - rng.uniform(0, 0.5),
                                 yaw=rng.uniform(-3, 3))).solutions[0]
        links = delta.spec.urdf.link_poses(delta.stand_in_joint_positions(q))
        assert np.max(np.abs(links['flange'] - delta.flange_in_base(q))) < 1e-12
