"""A line of robots headless: one belt, one world, a stack per robot, claims between them."""

from __future__ import annotations

import functools
from typing import Any

import pytest

from raapwaste_launch.headless import run_headless_trial
from raapwaste_launch.trial import TrialOptions
from tests.trial_reports import assert_every_piece_accounted

LINE = TrialOptions(robot='delta,ur5e', placement_rate_per_min=60.0, duration_s=45.0, seed=2)


@functools.cache
def line_report() -> dict[str, Any]:
    return run_headless_trial(LINE, planning_time_scale=0.0)


def test_both_robots_sort_and_no_piece_is_picked_twice() -> None:
    report = line_report()
    line = report['line']
    robots = line['robots']
    assert list(robots) == ['robot1', 'robot2']
    assert [r['robot'] for r in robots.values()] == ['delta', 'ur5e']
    assert [r['offset_m'] for r in robots.values()] == [0.0, 2.0]
    assert all(r['placed_correct'] > 0 for r in robots.values()), robots
    assert line['picked_twice'] == 0
    counts = report['counts']
    assert counts['placed_correct'] == sum(r['placed_correct'] for r in robots.values())
    assert counts['placed_wrong'] == 0 and counts['missed'] == 0, counts
    assert report['robot_cell_contacts']['count'] == 0
    assert_every_piece_accounted(report)
    assert report['bound'] is None  # one robot's bound; a line's is not built


def test_the_downstream_robot_takes_what_the_upstream_one_leaves() -> None:
    alone = run_headless_trial(TrialOptions(robot='delta', placement_rate_per_min=60.0,
                                            duration_s=45.0, seed=2), planning_time_scale=0.0)
    report = line_report()
    first = report['line']['robots']['robot1']
    # The same delta, the same stream: upstream, the line changes nothing for it.
    assert first['placed_correct'] == alone['counts']['placed_correct']
    assert report['counts']['placed_correct'] > alone['counts']['placed_correct']
    for robot in report['line']['robots'].values():
        assert robot['claiming']['lost_after_start'] == 0
        assert robot['claims']['claimed'] >= robot['placed_correct']


@pytest.mark.parametrize('robot, message', [
    ('ur5e,bogus', 'several of them joined by commas'),
    ('ur5e,ur5e,ur5e,ur5e,ur5e', 'at most 4'),
])
def test_a_bad_line_is_refused_before_anything_starts(robot: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TrialOptions(robot=robot).check(graph=False)


def test_when_a_robots_stack_dies_its_claims_lapse_and_the_line_goes_on() -> None:
    report = run_headless_trial(LINE, planning_time_scale=0.0, failures={'robot1': 15.0})
    line = report['line']
    assert line['failures'] == [{'robot': 'robot1', 't_s': 15.0}]
    second = line['robots']['robot2']
    assert second['claims']['peers_lapsed'] == 1  # once: the dead say nothing more
    assert line['claims_lapsed'] >= 1
    assert line['picked_twice'] == 0
    # Downstream took pieces the upstream robot sorts when it lives (a count would not show
    # it: a saturated downstream robot sorts as many either way, others among them).
    def sorted_by(trial: dict[str, Any], robot1: bool) -> set[int]:
        return {p['object_id'] for p in trial['timeline']['pieces'] if p['end'] == 'placed'
                and (p['bin_name'].endswith('@2') != robot1)}

    assert sorted_by(line_report(), robot1=True) & sorted_by(report, robot1=False)
    assert_every_piece_accounted(report)


def test_a_failure_must_name_a_robot_of_the_line() -> None:
    from raapwaste_launch.headless import HeadlessError

    with pytest.raises(HeadlessError, match='names a robot of a line'):
        run_headless_trial(TrialOptions(robot='delta', duration_s=1.0), 0.0,
                           failures={'robot1': 0.5})


def test_a_claim_kept_too_short_for_the_line_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    import dataclasses

    from raapwaste_bt.config import SortingConfig
    from raapwaste_launch import headless

    real = SortingConfig.from_values

    def short(values: Any) -> SortingConfig:
        return dataclasses.replace(real(values), claim_keep_s=5.0)

    monkeypatch.setattr(headless.SortingConfig, 'from_values', staticmethod(short))
    with pytest.raises(headless.HeadlessError,
                       match=r'claim_keep_s = 5 s .* allowed \[16, 3600\]'):
        run_headless_trial(TrialOptions(robot='delta,delta', duration_s=1.0), 0.0)
