"""Each pipeline stage's failure reported with its reason; bad inputs answered, never raised."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_scheduler.assembly import plan_violation, segment_samples
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.fakes import FakeCollisionWorld, FakeGantry
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.pipeline import PickPlacePipeline
from raapwaste_scheduler.projection import project
from raapwaste_scheduler.records import (
    ManipulationPlan,
    NoPlan,
    PlanFailure,
    ProjectedGrasp,
    SegmentName,
    Stage,
)
from raapwaste_scheduler.scheduler import Scheduler
from tests.raapwaste_scheduler.scheduler_scenes import available, grasp, scheduler

ROBOT = FakeGantry()
CONFIG = SchedulerConfig()
V = CONFIG.belt_speed_mps
T_PICK = 1.0


def _pg(x_m: float, y_m: float = 0.0, material: str = 'stone', t_s: float = T_PICK,
        target_bin: str = '') -> ProjectedGrasp:
    """A projection whose grasp is at (x_m, y_m) at time t_s."""
    cand = grasp(1, x_m - V * t_s, y_m, material=material)
    if target_bin:
        cand = cand.__class__(**{**cand.__dict__, 'target_bin': target_bin})
    return project(cand, [t_s], V)[0]


def _plan(pg: ProjectedGrasp, *boxes: tuple[tuple[float, float, float],
                                             tuple[float, float, float]],
          config: SchedulerConfig = CONFIG) -> ManipulationPlan | PlanFailure:
    world = FakeCollisionWorld(boxes=boxes)
    return PickPlacePipeline(ROBOT, world, config).plan(pg, StartState(ROBOT.home, 0.0))


def test_reference_case_is_feasible() -> None:
    assert isinstance(_plan(_pg(0.3, -0.1)), ManipulationPlan)


@pytest.mark.parametrize('case, stage, words', [
    ('outside', Stage.WORKSPACE, 'outside workspace'),
    ('too_soon', Stage.SYNCHRONISATION, 'approach takes'),
    ('tracking_accel', Stage.TRACKING, 'its limit'),
    ('approach_box', Stage.APPROACH, 'collision'),
    ('retreat_box', Stage.RETREAT, 'collision'),
    ('unknown_bin', Stage.PLACE_POSE, 'unknown bin'),
    ('bin_blocked', Stage.PLACE_APPROACH, 'collision'),
    ('bin_walled', Stage.PRE_PLACE, 'found no path'),
])
def test_each_stage_failure_is_reported_with_its_reason(case: str, stage: Stage,
                                                        words: str) -> None:
    x, y = 0.3, -0.1
    z = 0.04
    above_bin = ROBOT.place_configurations['bin_stone'][:3]
    result = {
        'outside': lambda: _plan(_pg(x, 2.0)),
        'too_soon': lambda: _plan(_pg(x, y, t_s=0.5)),
        'tracking_accel': lambda: _plan(_pg(x, y), config=CONFIG.replace(
            approach_height_m=0.5, descent_duration_s=0.05)),
        'approach_box': lambda: _plan(_pg(x, y), ((0.0, 0.0, 0.15), (0.14, 0.2, 0.3))),
        'retreat_box': lambda: _plan(_pg(x, y), ((x + 0.08, -0.3, z + 0.07),
                                                 (x + 0.2, 0.1, z + 0.2))),
        'unknown_bin': lambda: _plan(_pg(x, y, target_bin='bin_gold')),
        'bin_blocked': lambda: _plan(_pg(x, y), (tuple(above_bin - [0.05, 0.05, 0.045]),
                                                 tuple(above_bin + [0.05, 0.05, -0.035]))),
        'bin_walled': lambda: _plan(_pg(x, y), ((-0.7, 0.5, -0.1), (0.7, 0.55, 0.7))),
    }[case]()
    assert isinstance(result, PlanFailure), result
    assert result.stage is stage and words in result.reason


def test_direct_pre_place_collision_falls_back_to_ompl_path() -> None:
    wall = ((-0.6, 0.45, 0.0), (0.6, 0.5, 0.45))  # between belt and bins, passable above
    result = _plan(_pg(0.3, -0.1), wall)
    assert isinstance(result, ManipulationPlan), result
    pre = result.segment(SegmentName.PRE_PLACE)
    assert pre is not None and np.max(segment_samples(pre).q[:, 2]) > 0.45
    assert plan_violation(result, ROBOT, FakeCollisionWorld(boxes=(wall,)),
                          CONFIG.collision_dt_s) is None


@pytest.mark.parametrize('name', available())
def test_bad_inputs_are_answered_with_a_reason(name: str) -> None:
    sched = scheduler(name)
    home = sched.robot.home
    empty = sched.decide(home, 0.0)
    assert isinstance(empty, NoPlan) and 'queue empty' in empty.reason
    assert 'non-finite' in sched.push(grasp(1, math.nan)).reason
    bad_q = sched.decide([math.nan] * len(home), 0.0)
    assert isinstance(bad_q, NoPlan) and 'finite' in bad_q.reason
    assert isinstance(sched.decide(home[:-1], 0.0), NoPlan)
    assert isinstance(sched.decide(home, math.inf), NoPlan)
    x = float(sched.robot.fk(home)[0, 3])
    sched.push(grasp(2, x, material='gold'))  # no bin for it
    unknown = sched.decide(home, 0.0)
    assert isinstance(unknown, NoPlan)
    assert unknown.failures_by_stage.get(Stage.PLACE_POSE, 0) > 0
    assert any('unknown bin' in f.reason for f in unknown.failures)
    assert sched.last_stats is not None and sched.last_stats.queue_size == 1


def test_stale_grasps_are_pruned_on_every_decision() -> None:
    sched = Scheduler(ROBOT, FakeCollisionWorld(), CONFIG.replace(max_age_s=5.0))
    sched.push(grasp(1, 0.0, t_detect_s=0.0))       # 10 s old at t = 10
    sched.push(grasp(2, 0.55, t_detect_s=9.5))      # past the gantry's x = 0.6 at t = 10
    result = sched.decide(ROBOT.home, 10.0)
    assert isinstance(result, NoPlan) and 'stale' in result.reason
    assert sched.last_stats is not None and sched.last_stats.pruned == 2 and len(sched.queue) == 0
