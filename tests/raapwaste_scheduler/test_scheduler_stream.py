"""A realistic stream with the default parameters: objects seen by the cell's camera every ~3 s,
each robot planning one plan after another from the previous plan's end state and time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_scheduler.assembly import plan_violation
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.pipeline import _SWEEP_STEPS
from raapwaste_scheduler.records import ManipulationPlan
from raapwaste_scheduler.scheduler import CACHE_KEEP_S, Scheduler
from tests.raapwaste_scheduler.scheduler_scenes import (
    REAL_ROBOTS,
    available,
    robot_and_world,
    run_stream,
)

COUNT = 8
# The UR5e's cycle (~4.5 s: a long transfer to the bins) is longer than the 3 s arrival period,
# so it picks about two objects in three; the delta and the gantry keep up.
MIN_PICKED = {'ur5e': 4, 'delta': COUNT - 1, 'gantry': COUNT - 1}


@pytest.mark.parametrize('name', available(REAL_ROBOTS))
def test_defaults_keep_planning_a_camera_fed_stream(name: str) -> None:
    loaded = robot_and_world(name)
    assert loaded is not None
    robot, world = loaded
    config = SchedulerConfig()
    plans = run_stream(Scheduler(robot, world, config), COUNT)
    assert len(plans) >= MIN_PICKED[name], [p.object_id for p in plans]
    assert len({p.object_id for p in plans}) == len(plans)  # type: ignore[attr-defined]
    q, t_s = robot.home, 0.0
    for plan in plans:
        assert isinstance(plan, ManipulationPlan)
        assert plan.t_request_s >= t_s - 1e-9 and plan.start_time_s >= plan.t_request_s
        # from where the previous plan ended
        assert np.allclose(plan.segments[0].trajectory.points[0].positions, q)
        assert plan_violation(plan, robot, world, config.collision_dt_s) is None
        q, t_s = plan.end_positions, plan.end_time_s


def test_the_pipeline_forgets_the_projections_no_plan_can_pick_any_more() -> None:
    """A long stream does not grow the per-projection cache: what lies before a decision's
    start (less CACHE_KEEP_S, swept every few seconds) is forgotten."""
    loaded = robot_and_world('delta')
    assert loaded is not None
    sched = Scheduler(*loaded, SchedulerConfig())
    plans = run_stream(sched, 20)
    last_start_s = plans[-1].t_request_s  # type: ignore[attr-defined]
    sweep_s = _SWEEP_STEPS * sched.config.projection_step_s
    assert sched.pipeline.oldest_cached_t_s >= last_start_s - CACHE_KEEP_S - sweep_s
    sched.pipeline.forget_before(1e9)
    assert sched.pipeline.oldest_cached_t_s == math.inf


def test_the_path_planner_is_loaded_with_the_scheduler_not_at_its_first_fallback() -> None:
    """Loaded at its first use, OMPL took 1.2 s of a decision and stepped the node's memory up
    by 8 MB half an hour into a trial. A fresh interpreter: the import must not be cached."""
    import subprocess
    import sys

    script = ('import sys\n'
              'from raapwaste_robots.collision import CollisionWorld\n'
              'from raapwaste_robots.loader import load_cell, load_robot\n'
              'from raapwaste_scheduler.scheduler import Scheduler\n'
              'robot = load_robot("delta", "vacuum")\n'
              'assert "raapwaste_scheduler.planning" not in sys.modules\n'
              'Scheduler(robot, CollisionWorld(load_cell(), robot))\n'
              'print("raapwaste_scheduler.planning" in sys.modules)\n')
    out = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip().endswith('True'), out.stdout + out.stderr
