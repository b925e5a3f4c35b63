"""Robots and hand-built scenes shared by the scheduler tests."""

from __future__ import annotations

import functools

from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.fakes import FakeCollisionWorld, FakeGantry
from raapwaste_scheduler.pipeline import CollisionChecker
from raapwaste_scheduler.records import GraspCandidate, GripperKind
from raapwaste_scheduler.scheduler import Scheduler
from raapwaste_robots.model import RobotModel

REAL_ROBOTS = ('ur5e', 'delta', 'gantry')


@functools.cache
def robot_and_world(name: str) -> tuple[RobotModel, CollisionChecker] | None:
    """The fake or a real robot with its collision world; None when it does not load yet."""
    if name == 'fake':
        return FakeGantry(), FakeCollisionWorld()
    try:
        from raapwaste_robots.collision import CollisionWorld
        from raapwaste_robots.loader import load_cell, load_robot

        robot = load_robot(name, 'vacuum')
        return robot, CollisionWorld(load_cell(), robot)
    except Exception:  # noqa: BLE001 - a robot still being built is skipped, not failed
        return None


def reach_x_m(robot: RobotModel) -> float:
    """x of the tool at home: a belt position the robot surely reaches."""
    return float(robot.fk(robot.home)[0, 3])


def grasp(object_id: int, x_m: float, y_m: float = 0.0, t_detect_s: float = 0.0,
          material: str = 'stone', z_m: float = 0.04) -> GraspCandidate:
    """A vacuum grasp on the belt."""
    return GraspCandidate(object_id, material, GripperKind.VACUUM, x_m, y_m, z_m, 0.0,
                          t_detect_s)


def scheduler(name: str, **config: object) -> Scheduler:
    """A scheduler over robot ``name`` (tests skip the robots that do not load)."""
    loaded = robot_and_world(name)
    assert loaded is not None
    robot, world = loaded
    return Scheduler(robot, world, SchedulerConfig(**config))  # type: ignore[arg-type]


def upstream_limit_x_m(robot: RobotModel, y_m: float = 0.0, z_m: float = 0.05) -> float:
    """The smallest belt x the tool reaches pointing down (scan along the belt)."""
    import numpy as np

    from raapwaste_scheduler.records import top_down_pose

    x0 = float(robot.conveyor_T_base[0, 3])
    for x in np.arange(x0 - 3.0, x0 + 3.0, 0.01):
        if robot.workspace(top_down_pose(float(x), y_m, z_m, 0.0)).inside:
            return float(x)
    raise ValueError(f'{robot.name} reaches no belt position')


def available(names: tuple[str, ...] = ('fake',) + REAL_ROBOTS) -> list[object]:
    """pytest params of the robots, the ones that do not load yet marked skip."""
    import pytest

    return [pytest.param(n, marks=pytest.mark.skipif(robot_and_world(n) is None,
                                                      reason=f'{n} model not available yet'))
            for n in names]
