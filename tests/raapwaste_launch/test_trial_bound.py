"""Every trial report carries the clairvoyant bound of its stream: the same for every rule on
one seed, never below what the rule sorted, and the same as the seed's stream with the robot
idle (what a graph trial's report gets)."""

from __future__ import annotations

import functools
from dataclasses import replace
from typing import Any

import pytest

from raapwaste_launch.headless import run_headless_trial, seed_bound, trial_stream
from raapwaste_launch.trial import TrialOptions

SHORT = TrialOptions(robot='delta', placement_rate_per_min=40.0, duration_s=40.0, seed=3)
RULES = ('fifo', 'spt', 'slack', 'lookahead')


@functools.cache
def report(rule: str) -> dict[str, Any]:
    return run_headless_trial(replace(SHORT, rule=rule), planning_time_scale=0.0)


@pytest.mark.parametrize('rule', RULES)
def test_no_rule_sorts_more_than_the_bound(rule: str) -> None:
    r = report(rule)
    bound = r['bound']
    assert r['counts']['placed_correct'] <= bound['pieces'] <= bound['pickable_pieces']
    assert bound['pickable_pieces'] <= bound['stream_pieces'] <= r['counts']['spawned']
    assert bound['per_min'] == pytest.approx(bound['pieces'] / (SHORT.duration_s / 60.0))
    assert bound['efficiency'] == pytest.approx(
        r['metrics']['sorting_throughput_per_min'] / bound['per_min'])


def test_every_rule_faces_the_same_bound() -> None:
    assert len({(report(rule)['bound']['pieces'], report(rule)['bound']['options'])
                for rule in RULES}) == 1


def test_the_idle_robots_stream_is_the_trials() -> None:
    """The stream with the robot idle gives the trial's bound (the robot works downstream of
    the camera and of the spawning)."""
    idle = seed_bound(replace(SHORT, rule='spt'))
    assert idle.pieces == report('spt')['bound']['pieces']
    assert idle.options == report('spt')['bound']['options']


def test_a_seeds_bound_is_computed_once_for_all_rules() -> None:
    first = seed_bound(replace(SHORT, rule='fifo', report_dir='a'))
    assert seed_bound(replace(SHORT, rule='lookahead', report_dir='b')) is first
    assert seed_bound(replace(SHORT, seed=SHORT.seed + 1)) is not first


def test_the_stream_is_each_piece_once_in_detection_order() -> None:
    stream = trial_stream(replace(SHORT, duration_s=20.0))
    ids = [c.object_id for c in stream]
    assert len(ids) == len(set(ids)) > 0
    assert [c.t_detect_s for c in stream] == sorted(c.t_detect_s for c in stream)
