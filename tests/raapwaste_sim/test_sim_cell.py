"""The real robots and cell of raapwaste_robots in the sim: poses agree with the models."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from raapwaste_robots import load_cell, load_robot
from raapwaste_robots.materials import Material
from raapwaste_sim.camera import BeltCamera
from raapwaste_sim.config import (
    SimConfig,
    SpawnConfig,
    belt_config_from_cell,
    camera_config_from_cell,
)
from raapwaste_sim.controller import ErrorCode, GoalStatus, TrajectoryGoal
from raapwaste_sim.mount import mount_from_model
from raapwaste_sim.trajectory import TrajectoryPoint
from raapwaste_sim.world import SimWorld

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope='module')
def cell():
    return load_cell()


@pytest.mark.parametrize(('robot', 'gripper'), [('ur5e', 'vacuum'), ('ur5e', 'finger'),
                                                 ('delta', 'vacuum'), ('gantry', 'finger')])
def test_robot_tcp_in_the_sim_matches_the_model_fk(cell, robot: str, gripper: str) -> None:
    """The URDF in pybullet (the delta through its stand-in mapping) agrees with the model."""
    model = load_robot(robot, gripper)
    config = SimConfig(belt=belt_config_from_cell(cell), spawn=SpawnConfig(rate_per_min=0.0))
    with SimWorld(config, mount_from_model(model), cell, np.random.default_rng(0)) as world:
        np.testing.assert_allclose(world.tcp_pose(), model.fk(model.home), atol=1e-6)
        for name, q in model.place_configurations.items():
            goal = TrajectoryGoal(model.joint_names, (TrajectoryPoint(tuple(q), 2.5),))
            handle = world.controller.submit(goal, world.t_s, world.joint_state().positions)
            # Positions only: linear, so the drive brakes after the end (a velocity step).
            world.run_until(world.t_s + 3.0)
            assert handle.status is GoalStatus.SUCCEEDED
            np.testing.assert_allclose(world.tcp_pose(), model.fk(q), atol=1e-6)
            assert world.tcp_pose()[2, 3] > cell.bins[name][2, 3]  # above the rim


def test_cell_camera_and_bins_are_used(cell) -> None:
    cam = BeltCamera(camera_config_from_cell(cell))
    np.testing.assert_allclose(cam.conveyor_T_camera, cell.camera.conveyor_T_camera, atol=1e-9)
    model = load_robot('ur5e', 'vacuum')
    with SimWorld(SimConfig(spawn=SpawnConfig(rate_per_min=0.0)), mount_from_model(model), cell,
                  np.random.default_rng(0)) as world:
        assert world.material_bins[Material.STONE] == 'bin_stone'
        # Drop a piece into bin_wood from above the rim: ground truth says placed there.
        spec = world.make_object(Material.WOOD)
        rim = cell.bins['bin_wood'][:3, 3]
        world.spawn(spec, x_m=float(rim[0]))
        world.client.resetBasePositionAndOrientation(
            world.client.getNumBodies() - 1, [rim[0], rim[1], rim[2] + 0.1], [0, 0, 0, 1])
        world.step(240)
        placed = [(e.object_id, e.bin_name) for e in world.events if e.kind.value == 'placed']
        assert placed == [(spec.object_id, 'bin_wood')]


@pytest.mark.parametrize(('move_rad', 'duration_s', 'expected'), [
    (0.2, 0.01, ErrorCode.PATH_TOLERANCE_VIOLATED),  # a jump in one sample
    (1.5, 0.1, ErrorCode.PATH_TOLERANCE_VIOLATED),  # 15 rad/s; the UR5e's limit is 3.14
    (1.5, 2.0, ErrorCode.SUCCESSFUL),  # within the limits
])
def test_the_drive_cannot_follow_what_the_arm_could_not(cell, move_rad: float,
                                                         duration_s: float,
                                                         expected: ErrorCode) -> None:
    """With the shipped controller and drive settings, a plan beyond the UR5e's velocity or
    acceleration limits falls behind and aborts on its path tolerance, as on the arm."""
    from raapwaste_sim.settings import SIM_PARAMS, SimSettings

    values = {spec.name: spec.default for spec in SIM_PARAMS}
    shipped = yaml.safe_load((REPO / 'config' / 'sim.yaml').read_text())
    values.update(shipped['raapwaste_sim']['ros__parameters'])
    settings = SimSettings.from_values(values)
    model = load_robot('ur5e', 'vacuum')
    config = replace(settings.sim, spawn=SpawnConfig(rate_per_min=0.0))
    with SimWorld(config, mount_from_model(model), cell, np.random.default_rng(0),
                  settings.controller) as world:
        world.run_until(0.1)
        q0 = world.joint_state().positions
        q1 = (q0[0] + move_rad, *q0[1:])
        zero = tuple(0.0 for _ in q0)
        goal = TrajectoryGoal(model.joint_names, (
            TrajectoryPoint(tuple(q1), duration_s, zero, zero),))
        handle = world.controller.submit(goal, world.t_s, q0)
        world.run_until(world.t_s + duration_s + 1.0)
        assert handle.result is not None, handle.status
        assert handle.result.error_code is expected, handle.result.error_string
