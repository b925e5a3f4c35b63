"""Robots and hand-built scenes shared by the scheduler tests."""

from __future__ import annotations

import functools

from raapwaste_robots.model import RobotModel
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.fakes import FakeCollisionWorld, FakeGantry
from raapwaste_scheduler.motions import CollisionChecker, StartState
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import GraspCandidate, GripperKind, ManipulationPlan
from raapwaste_scheduler.scheduler import Scheduler

REAL_ROBOTS = ('ur5e', 'delta', 'gantry')


@functools.cache
def robot_and_world(name: str) -> tuple[RobotModel, CollisionChecker]:
    """The fake or a real robot with its collision world. A robot that does not load fails
    the tests that use it: a broken loader must not turn them into skips."""
    if name == 'fake':
        return FakeGantry(), FakeCollisionWorld()
    from raapwaste_robots.collision import CollisionWorld
    from raapwaste_robots.loader import load_cell, load_robot

    robot = load_robot(name, 'vacuum')
    return robot, CollisionWorld(load_cell(), robot)


def reach_x_m(robot: RobotModel) -> float:
    """x of the tool at home: a belt position the robot surely reaches."""
    return float(robot.fk(robot.home)[0, 3])


def grasp(object_id: int, x_m: float, y_m: float = 0.0, t_detect_s: float = 0.0,
          material: str = 'stone', z_m: float = 0.04) -> GraspCandidate:
    """A vacuum grasp on the belt."""
    return GraspCandidate(object_id, material, GripperKind.VACUUM, x_m, y_m, z_m, 0.0,
                          t_detect_s)


def scheduler(name: str, **config: object) -> Scheduler:
    """A scheduler over robot ``name`` (a real one in the shared cell)."""
    robot, world = robot_and_world(name)
    cell = None
    if name != 'fake':
        from raapwaste_robots.loader import load_cell

        cell = load_cell()
    return Scheduler(robot, world, SchedulerConfig(**config), cell=cell)  # type: ignore[arg-type]


def first_plan(sched: Scheduler, x_m: float = -0.3) -> ManipulationPlan:
    """The earliest feasible plan from home for a grasp at ``x_m`` on the belt's centre line,
    over the projections a decision at time 0 makes."""
    c = sched.config
    times = projection_times(c.min_lead_s, c.projection_count, c.projection_step_s)
    start = StartState(sched.robot.home, 0.0)
    for pg in project(grasp(1, x_m, 0.0), times, c.belt_speed_mps):
        plan = sched.pipeline.plan(pg, start)
        if isinstance(plan, ManipulationPlan):
            return plan
    raise AssertionError('no plan')


def upstream_limit_x_m(robot: RobotModel, y_m: float = 0.0, z_m: float = 0.05) -> float:
    """The smallest belt x the tool reaches pointing down (scan along the belt)."""
    import numpy as np

    from raapwaste_scheduler.records import top_down_pose

    x0 = float(robot.conveyor_T_base[0, 3])
    for x in np.arange(x0 - 3.0, x0 + 3.0, 0.01):
        if robot.workspace(top_down_pose(float(x), y_m, z_m, 0.0)).inside:
            return float(x)
    raise ValueError(f'{robot.name} reaches no belt position')


def available(names: tuple[str, ...] = ('fake',) + REAL_ROBOTS) -> list[str]:
    """The robots the scheduler tests run on (each one must load)."""
    return list(names)


def camera_x_m() -> float:
    """Belt x under the shared cell's camera: where objects are first detected."""
    from raapwaste_robots.loader import load_cell

    camera = load_cell().camera
    assert camera is not None
    return float(camera.conveyor_T_camera[0, 3])


def stream_arrivals(count: int, period_s: float = 3.0, seed: int = 0) -> list[GraspCandidate]:
    """The objects of :func:`run_stream`: detected under the camera every ``period_s``
    (jittered), materials in turn."""
    import numpy as np

    rng = np.random.default_rng(seed)
    x_cam = camera_x_m()
    t_seen = [i * period_s + float(rng.uniform(-0.5, 0.5)) + 0.5 for i in range(count)]
    return [grasp(i, x_cam, float(rng.uniform(-0.15, 0.15)), t_detect_s=t,
                  material=('stone', 'wood', 'plastic')[i % 3])
            for i, t in enumerate(t_seen)]


def run_stream(sched: Scheduler, count: int, period_s: float = 3.0,
               seed: int = 0) -> list[object]:
    """A closed loop without the sim: ``count`` objects detected under the camera every
    ``period_s`` (jittered), pushed when seen; the robot plans one plan after another, each
    from the previous plan's end state and time, and waits 0.2 s when nothing is feasible.
    Returns the plans in order."""
    arrivals = stream_arrivals(count, period_s, seed)
    q, t_s = sched.robot.home, 0.0
    plans: list[object] = []
    pushed = 0
    t_end = arrivals[-1].t_detect_s + 8.0  # the last object has long left every workspace
    while t_s < t_end:
        while pushed < count and arrivals[pushed].t_detect_s <= t_s:
            sched.push(arrivals[pushed])
            pushed += 1
        plan = sched.decide(q, t_s)
        if hasattr(plan, 'segments'):
            plans.append(plan)
            q, t_s = plan.end_positions, plan.end_time_s  # type: ignore[attr-defined]
        else:
            t_s += 0.2
    return plans
