"""Collision world on python-fcl: free at home, the belt collides, allowed contact, segments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_robots import RobotModel, load_cell, load_robot
from raapwaste_robots.collision import GRASP_CONTACT, CollisionWorld
from raapwaste_robots.transforms import make_transform


@pytest.fixture(scope='module', params=('ur5e', 'delta', 'gantry'))
def world(request: pytest.FixtureRequest) -> CollisionWorld:
    return CollisionWorld(load_cell(), load_robot(request.param))


def tcp_down(robot: RobotModel, x: float, y: float, z: float) -> np.ndarray:
    result = robot.nearest_ik(make_transform((x, y, z), (math.pi, 0.0, 0.0)), robot.home)
    assert result.reachable, result.detail
    return result.solutions[0]


def test_home_and_place_configurations_are_free_with_clearance(world: CollisionWorld) -> None:
    robot = world.robot
    for q in [robot.home, *robot.place_configurations.values()]:
        check = world.check(q)
        assert check.free, check.pair
        assert check.min_clearance_m > 0.02
        assert world.is_free(q)
        assert world.min_clearance(q) == pytest.approx(check.min_clearance_m)


def test_tool_through_the_belt_collides(world: CollisionWorld) -> None:
    q = tcp_down(world.robot, 0.0, 0.0, -0.06)
    assert not world.is_free(q)
    assert not world.is_free(q, allowed=GRASP_CONTACT)  # deeper than the belt slab allows
    assert world.min_clearance(q) == 0.0


def test_grasp_contact_with_the_belt_top_is_allowed_only_on_request(
        world: CollisionWorld) -> None:
    q = tcp_down(world.robot, 0.1, 0.05, -0.001)
    check = world.check(q)
    assert not check.free
    assert set(check.pair or ()) == {'gripper', 'belt'}
    allowed = world.check(q, allowed=GRASP_CONTACT)
    assert allowed.free
    assert allowed.min_clearance_m > 0.0


def test_segment_reports_the_first_colliding_sample(world: CollisionWorld) -> None:
    robot = world.robot
    samples = [tcp_down(robot, 0.0, 0.0, z) for z in np.linspace(0.2, -0.05, 11)]
    result = world.check_segment(samples)
    assert not result.free
    assert result.first_collision_index is not None
    index = result.first_collision_index
    assert all(world.is_free(q) for q in samples[:index])
    assert 0 < index < len(samples)
    free = world.check_segment(samples[:index])
    assert free.free and free.first_collision_index is None
    assert 0.0 <= free.min_clearance_m < 0.05
    assert world.check_segment(samples[:index], clearance=False).free


def test_non_finite_joint_state_is_not_free(world: CollisionWorld) -> None:
    q = np.full(len(world.robot.joint_names), np.nan)
    assert not world.is_free(q)
    assert world.check(q).detail
    segment = world.check_segment([world.robot.home, q])
    assert segment.first_collision_index == 1
