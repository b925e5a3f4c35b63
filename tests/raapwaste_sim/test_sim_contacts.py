"""The sim counts every robot-cell contact by ground truth: none on a clean move, each one that
begins when a link runs into the cell."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_robots import load_cell, load_robot
from raapwaste_sim.config import SimConfig, SpawnConfig, belt_config_from_cell
from raapwaste_sim.controller import GoalStatus, TrajectoryGoal
from raapwaste_sim.mount import mount_from_model
from raapwaste_sim.trajectory import TrajectoryPoint
from raapwaste_sim.world import SimWorld


def _world(robot: str) -> tuple[SimWorld, object]:
    cell = load_cell(name=robot)
    model = load_robot(robot, cell=robot)
    config = SimConfig(belt=belt_config_from_cell(cell), spawn=SpawnConfig(rate_per_min=0.0))
    return SimWorld(config, mount_from_model(model), cell, np.random.default_rng(0)), model


def _move(world: SimWorld, model: object, q: np.ndarray, duration_s: float = 2.0) -> None:
    goal = TrajectoryGoal(model.joint_names, (TrajectoryPoint(tuple(q), duration_s),))  # type: ignore[attr-defined]
    handle = world.controller.submit(goal, world.t_s, world.joint_state().positions)
    world.run_until(world.t_s + duration_s + 0.5)
    assert handle.status is GoalStatus.SUCCEEDED


@pytest.mark.parametrize('robot', ['ur5e', 'delta', 'gantry'])
def test_moves_between_home_and_the_bins_touch_nothing(robot: str) -> None:
    world, model = _world(robot)
    with world:
        for q in model.place_configurations.values():  # type: ignore[attr-defined]
            _move(world, model, q)
            _move(world, model, model.home)  # type: ignore[attr-defined]
        assert world.cell_contacts == ()


def test_a_link_run_into_the_belt_frame_is_a_contact_counted_once() -> None:
    world, model = _world('ur5e')
    down = model.fk(model.home).copy()  # type: ignore[attr-defined]
    down[:3, 3] = (0.0, -0.2, -0.35)  # the wrist well into the conveyor's frame
    q_low = model.nearest_ik(down, model.home).solutions[0]  # type: ignore[attr-defined]
    with world:
        _move(world, model, q_low)
        world.run_until(world.t_s + 1.0)  # still touching: not counted again
        contacts = world.cell_contacts
        assert len(contacts) >= 1
        assert {c.body for c in contacts} >= {'belt_frame'}
        assert len({(c.link, c.body) for c in contacts}) == len(contacts)
        assert all(c.depth_m >= 0.0 for c in contacts)
