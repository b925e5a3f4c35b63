"""A short headless trial sorts objects by ground truth, in the metrics node's report shape."""

from __future__ import annotations

import functools
import io
import json
from pathlib import Path
from typing import Any

import pytest

from raapwaste_launch.headless import MODE, HeadlessError, main, run_headless_trial
from raapwaste_launch.trial import TrialOptions
from tests.trial_reports import assert_every_piece_accounted

SHORT = TrialOptions(robot='delta', rule='SPT', placement_rate_per_min=20.0, duration_s=45.0,
                     seed=3)


@functools.cache
def short_report() -> dict[str, Any]:
    """One 45 s delta trial, planning taking no sim time (reproducible)."""
    return run_headless_trial(SHORT, planning_time_scale=0.0)


def test_objects_are_really_sorted_into_their_bins() -> None:
    report = short_report()
    counts = report['counts']
    assert report['metrics']['sorting_throughput_per_min'] > 0.0
    assert counts['placed_correct'] > 0 and counts['placed_wrong'] == 0
    assert report['metrics']['sorting_throughput_per_min'] == pytest.approx(
        counts['placed_correct'] / (SHORT.duration_s / 60.0))
    assert_every_piece_accounted(report)


@pytest.mark.parametrize('robot', ['ur5e', 'delta'])
def test_the_finger_gripper_sorts_into_the_right_bins(robot: str) -> None:
    """By the sim's ground truth (the metrics count its events): every approach a grasp, every
    grasp in its bin, none in a wrong one, and no plan refused at its start."""
    options = TrialOptions(robot=robot, gripper='finger', placement_rate_per_min=20.0,
                           duration_s=60.0, seed=3)
    report = run_headless_trial(options, planning_time_scale=0.0)
    counts = report['counts']
    assert report['trial']['gripper'] == 'finger'
    assert counts['placed_correct'] >= 5 and counts['placed_wrong'] == 0, counts
    assert counts['missed'] == 0 and counts['dropped'] == 0, counts
    assert counts['grasped'] == counts['approached'], counts
    assert counts['placed_correct'] >= counts['grasped'] - 1, counts  # one may be in the air
    outcomes = report['run']['executor_outcomes']
    assert 'START_STATE_MISMATCH' not in outcomes, outcomes
    assert_every_piece_accounted(report)


def test_counts_are_consistent() -> None:
    c = short_report()['counts']
    assert c['plan_executed'] <= c['detected'] <= c['spawned']
    assert c['grasped'] <= c['approached']
    assert c['missed'] == c['approached'] - c['grasped']
    assert c['placed_correct'] + c['placed_wrong'] <= c['grasped']
    assert c['dropped'] <= c['grasped']
    by_material = short_report()['by_material']
    for key in ('spawned', 'detected', 'placed_correct', 'grasped', 'on_belt_at_end',
                'held_at_end'):
        assert sum(m[key] for m in by_material.values()) == c[key]
    assert_every_piece_accounted(short_report())


def test_report_says_headless_and_records_the_trial() -> None:
    report = short_report()
    assert report['mode'] == MODE == 'headless (one process, no DDS)'
    assert report['trial'] == {'robot': 'delta', 'gripper': 'vacuum', 'rule': 'SPT',
                               'placement_rate_per_min': 20.0, 'seed': 3, 'duration_s': 45.0,
                               'detector': 'ground_truth', 'cell': 'delta',
                               'motion_profile': 'default'}  # the robot's own cell
    assert report['robot_cell_contacts'] == {'count': 0, 'first': []}
    assert report['valid']
    assert report['metrics']['elapsed_s'] == 45.0
    assert report['run']['plans'] > 0
    riding = report['run']['sim_riding']  # still pieces rode the belt kinematically
    assert riding['slept'] > 0 and riding['woken'] <= riding['slept']


def test_same_seed_same_result_when_planning_takes_no_sim_time() -> None:
    again = run_headless_trial(SHORT, planning_time_scale=0.0)
    assert again['counts'] == short_report()['counts']
    assert again['metrics'] == short_report()['metrics']


def test_printed_output_and_report_file_say_headless(tmp_path: Path) -> None:
    out = io.StringIO()
    options = TrialOptions(robot='gantry', duration_s=20.0, seed=2, report_dir=str(tmp_path))
    report = run_headless_trial(options, planning_time_scale=0.0, out=out)
    text = out.getvalue()
    assert 'headless (one process, no DDS)' in text and 'ST ' in text
    assert json.loads((tmp_path / 'report.json').read_text()) == json.loads(json.dumps(report))


def test_json_option_prints_one_json_object_on_stdout(capfd: pytest.CaptureFixture[str]) -> None:
    assert main(['--robot', 'delta', '--duration-s', '5', '--planning-time-scale', '0',
                 '--json']) == 0
    out = capfd.readouterr().out  # the file descriptor: pybullet's C-level prints included
    assert json.loads(out)['mode'] == MODE


def test_perception_detector_is_refused_with_the_option_named() -> None:
    with pytest.raises(HeadlessError, match='--detector'):
        run_headless_trial(TrialOptions(detector='perception', duration_s=5.0))


def test_bad_option_is_a_value_error_naming_it() -> None:
    with pytest.raises(ValueError, match='--duration-s'):
        run_headless_trial(TrialOptions(duration_s=0.0))
