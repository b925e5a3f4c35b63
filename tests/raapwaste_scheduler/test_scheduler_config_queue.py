"""SchedulerConfig validation, the grasp queue and the projection along the belt."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from raapwaste_scheduler.config import SchedulerConfig, load_scheduler_config
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.queue import GraspQueue, PushOutcome
from tests.raapwaste_scheduler.scheduler_scenes import grasp

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'scheduler.yaml'


@pytest.mark.parametrize('name, value', [
    ('belt_speed_mps', -0.1), ('projection_count', 0), ('projection_step_s', 0.0),
    ('max_age_s', math.nan), ('approach_height_m', 2.0), ('workers', 0),
    ('parallel', 'gpu'), ('planner', 'astar'), ('projection_count', 2.5),
])
def test_config_out_of_range_names_the_parameter(name: str, value: object) -> None:
    with pytest.raises(ValueError, match=name):
        SchedulerConfig(**{name: value})  # type: ignore[arg-type]


def test_config_from_parameters_maps_materials_to_bins() -> None:
    cfg = SchedulerConfig.from_parameters({'rule': 'fifo', 'materials': ['stone', 'wood'],
                                           'bins': ['bin_a', 'bin_b']})
    assert cfg.rule == 'fifo' and cfg.material_bins == {'stone': 'bin_a', 'wood': 'bin_b'}
    with pytest.raises(ValueError, match='materials'):
        SchedulerConfig.from_parameters({'materials': ['stone'], 'bins': []})
    with pytest.raises(ValueError, match='bogus'):
        SchedulerConfig.from_parameters({'bogus': 1})


def test_config_yaml_file_loads() -> None:
    cfg = SchedulerConfig.from_yaml(CONFIG)
    assert cfg.projection_count >= 1 and cfg.material_bins


@pytest.mark.parametrize('robot', ['ur5e', 'delta', 'gantry'])
def test_each_robots_timing_overlays_the_shared_file_as_the_launch_merges_them(
        robot: str) -> None:
    from raapwaste_launch.headless import node_parameters
    from raapwaste_launch.trial import TrialOptions
    from raapwaste_scheduler.parameters import parameter_specs

    shared = SchedulerConfig.from_yaml(CONFIG)
    own = load_scheduler_config(robot)
    names = {spec.name for spec in parameter_specs()}
    launched = node_parameters(TrialOptions(robot=robot))['raapwaste_scheduler']
    merged = SchedulerConfig.from_parameters({k: v for k, v in launched.items() if k in names})
    assert own.replace(rule=merged.rule) == merged
    assert (own.descent_duration_s, own.retreat_duration_s) != (
        shared.descent_duration_s, shared.retreat_duration_s)
    assert load_scheduler_config(robot, rule='fifo').rule == 'fifo'


def test_a_robot_without_its_own_timing_gets_the_shared_file(tmp_path: Path) -> None:
    (tmp_path / 'scheduler.yaml').write_text(CONFIG.read_text())
    assert load_scheduler_config('ur5e', tmp_path) == SchedulerConfig.from_yaml(CONFIG)
    (tmp_path / 'scheduler').mkdir()
    (tmp_path / 'scheduler' / 'ur5e.yaml').write_text('other_node: {}\n')
    with pytest.raises(ValueError, match='raapwaste_scheduler'):
        load_scheduler_config('ur5e', tmp_path)


def test_queue_update_replaces_but_keeps_arrival_rank() -> None:
    q = GraspQueue()
    assert q.push(grasp(7, 0.0)).outcome is PushOutcome.ADDED
    assert q.push(grasp(8, 0.1)).outcome is PushOutcome.ADDED
    assert q.push(grasp(7, 0.2, t_detect_s=1.0)).outcome is PushOutcome.UPDATED
    (rank7, c7), (rank8, _) = q.snapshot()
    assert (rank7, rank8, c7.object_id, c7.x_m) == (0, 1, 7, 0.2)


def test_queue_rejects_non_finite_grasp_with_reason() -> None:
    result = GraspQueue().push(grasp(1, math.nan))
    assert result.outcome is PushOutcome.REJECTED and 'non-finite' in result.reason


def test_queue_prunes_old_and_passed_candidates() -> None:
    q = GraspQueue()
    q.push(grasp(1, 0.0, t_detect_s=0.0))     # too old at t = 30
    q.push(grasp(2, 0.5, t_detect_s=29.0))    # x = 0.85 at t = 30: passed x = 0.8
    q.push(grasp(3, -1.0, t_detect_s=29.0))   # still upstream: kept
    pruned = q.prune(30.0, max_age_s=20.0, belt_speed_mps=0.35, downstream_x_m=0.8)
    assert sorted(p.candidate.object_id for p in pruned) == [1, 2]
    assert any('old' in p.reason for p in pruned) and any('passed' in p.reason for p in pruned)
    assert [c.object_id for _, c in q.snapshot()] == [3]


def test_queue_claimed_object_ignores_updates_until_released() -> None:
    q = GraspQueue()
    q.push(grasp(1, 0.0))
    q.claim(1)
    assert len(q) == 0 and q.push(grasp(1, 0.1)).outcome is PushOutcome.REJECTED
    assert q.release(1) and not q.release(1)
    assert q.push(grasp(1, 0.1)).outcome is PushOutcome.UPDATED


def test_a_released_object_is_queued_again_as_last_seen_in_its_rank() -> None:
    # the camera, upstream, may see it no more: the queue keeps the grasp it had when claimed
    q = GraspQueue()
    for object_id in (1, 2, 3):
        q.push(grasp(object_id, object_id / 10))
    q.push(grasp(2, 0.25))
    q.claim(2)
    assert [c.object_id for _, c in q.snapshot()] == [1, 3]
    assert q.release(2)
    assert [(c.object_id, c.x_m) for _, c in q.snapshot()] == [(1, 0.1), (2, 0.25), (3, 0.3)]
    assert not q.release(7)  # never claimed


def test_claims_are_forgotten_by_the_age_rule() -> None:
    q = GraspQueue()
    q.push(grasp(1, 0.0, t_detect_s=0.0))
    q.claim(1)
    q.prune(10.0, max_age_s=20.0, belt_speed_mps=0.35, downstream_x_m=10.0)
    assert q.push(grasp(1, 0.0, t_detect_s=10.0)).outcome is PushOutcome.REJECTED
    q.prune(30.0, max_age_s=20.0, belt_speed_mps=0.35, downstream_x_m=100.0)
    assert not q.release(1)


def test_projection_times_lie_on_the_step_grid() -> None:
    times = projection_times(1.234, 4, 0.1)
    assert np.allclose(times, [1.3, 1.4, 1.5, 1.6])


def test_projection_translates_along_belt_bound_to_its_time() -> None:
    cand = grasp(1, 0.1, y_m=0.05, t_detect_s=2.0)
    pgs = project(cand, [2.5, 3.0], belt_speed_mps=0.4)
    assert [pg.t_s for pg in pgs] == [2.5, 3.0] and [pg.index for pg in pgs] == [0, 1]
    assert np.allclose(pgs[1].conveyor_T_grasp[:3, 3], [0.1 + 0.4 * 1.0, 0.05, 0.04])
    assert np.allclose(pgs[1].conveyor_T_grasp[:3, 2], [0.0, 0.0, -1.0])  # tool looks down
