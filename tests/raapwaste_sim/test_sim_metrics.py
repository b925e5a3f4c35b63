"""ST, SR and GS on hand-made event lists."""

from __future__ import annotations

import json

import pytest

from raapwaste_robots.materials import Material
from raapwaste_sim.events import EventKind, SimEvent
from raapwaste_sim.metrics import Fate, MetricsAccumulator, Rejected, compute_metrics

S, W, P = Material.STONE, Material.WOOD, Material.PLASTIC


def ev(t: float, kind: EventKind, oid: int, material: Material | None = None,
       bin_name: str = '') -> SimEvent:
    return SimEvent(t, kind, oid, material, bin_name=bin_name)


def trial() -> list[SimEvent]:
    """6 objects: 0 sorted, 1 wrong bin, 2 missed then grasped and sorted, 3 missed only,
    4 grasped then dropped, 5 never approached (left the belt)."""
    mats = {0: S, 1: W, 2: P, 3: S, 4: W, 5: P}
    events = [ev(0.0, EventKind.SPAWNED, i, m) for i, m in mats.items()]
    events += [
        ev(10, EventKind.GRASPED, 0, S), ev(12, EventKind.PLACED, 0, S, 'stone'),
        ev(20, EventKind.GRASPED, 1, W), ev(22, EventKind.PLACED, 1, W, 'stone'),
        ev(30, EventKind.MISSED, 2, P), ev(31, EventKind.GRASPED, 2, P),
        ev(33, EventKind.PLACED, 2, P, 'plastic'),
        ev(40, EventKind.MISSED, 3, S),
        ev(50, EventKind.GRASPED, 4, W), ev(51, EventKind.DROPPED, 4, W),
        ev(60, EventKind.LEFT_BELT, 5, P),
        ev(70, EventKind.MISSED, -1, None),
    ]
    return events


def test_metrics_follow_the_paper_definitions() -> None:
    report = compute_metrics(trial(), detected_ids=[0, 1, 2, 3, 4], duration_s=120.0)
    t = report.totals
    assert (t.spawned, t.detected, t.approached, t.grasped) == (6, 5, 6, 4)
    assert t.plan_executed == 3
    assert (t.placed_correct, t.placed_wrong, t.missed, t.dropped, t.left_belt) == (2, 1, 2, 1, 1)
    assert report.st_per_min == pytest.approx(2 / 2.0)  # 2 sorted in 2 min
    assert report.sr_percent == pytest.approx(100.0 * 3 / 5)  # 0, 1, 2 went into a bin
    assert report.gs_percent == pytest.approx(100.0 * 4 / 6)  # incl. the unattributed miss


def test_counts_per_material() -> None:
    report = compute_metrics(trial(), detected_ids=[0, 1, 2, 3, 4], duration_s=120.0)
    stone, wood = report.by_material['stone'], report.by_material['wood']
    assert (stone.approached, stone.grasped, stone.missed, stone.placed_correct) == (2, 1, 1, 1)
    assert (wood.placed_wrong, wood.dropped, wood.grasped) == (1, 1, 2)
    assert report.by_material['plastic'].left_belt == 1


def test_material_bins_mapping_decides_correctness() -> None:
    report = compute_metrics(trial(), [0, 1, 2], 60.0,
                             material_bins={W: 'stone', S: 'stone', P: 'plastic'})
    assert report.totals.placed_correct == 3 and report.totals.placed_wrong == 0


def test_knocked_off_objects_are_not_drops() -> None:
    events = [ev(0, EventKind.SPAWNED, 0, S), ev(5, EventKind.DROPPED, 0, S)]
    report = compute_metrics(events, [0], 60.0)
    assert report.totals.dropped == 0 and report.totals.fell_off_belt == 1


def test_a_piece_pushed_into_a_bin_without_a_grasp_is_neither_sorted_nor_a_plan() -> None:
    # 0 knocked off the belt into its own bin, 1 into another: no robot carried either there
    events = [ev(0, EventKind.SPAWNED, 0, S), ev(0, EventKind.SPAWNED, 1, W),
              ev(5, EventKind.PLACED, 0, S, 'stone'), ev(6, EventKind.PLACED, 1, W, 'stone'),
              ev(7, EventKind.GRASPED, 1, W)]
    acc = MetricsAccumulator()
    acc.add_events(events)
    for oid in (0, 1):
        acc.add_detection(oid)
    report = acc.report(60.0)
    t = report.totals
    assert (t.pushed_into_bin, t.placed_correct, t.placed_wrong, t.plan_executed) == (2, 0, 0, 0)
    assert (report.st_per_min, report.sr_percent) == (0.0, 0.0)
    assert t.unaccounted == 0 and report.rejected == {
        Rejected.AFTER_END.value: 1}  # nothing grasps a piece already in a bin
    assert acc.per_robot(['robot1'], 60.0)['robot1']['placed_wrong_bin'] == 0


def test_empty_trial_reports_zeros_not_errors() -> None:
    report = MetricsAccumulator().report(0.0)
    assert (report.st_per_min, report.sr_percent, report.gs_percent) == (0.0, 0.0, 0.0)


def test_live_report_grows_and_final_json_round_trips() -> None:
    acc = MetricsAccumulator()
    events = trial()
    acc.add_events(events[:8])
    acc.add_detection(0)
    live = acc.report(30.0)
    assert live.totals.placed_correct == 1 and live.sr_percent == 100.0
    acc.add_events(events[8:])
    final = json.loads(acc.report(120.0).to_json())
    assert final['totals']['placed_correct'] == 2
    assert set(final['by_material']) == {'stone', 'wood', 'plastic'}
    assert {'st_per_min', 'sr_percent', 'gs_percent', 'duration_s'} <= set(final)


def test_perception_ids_count_as_detections_and_credit_placed_objects() -> None:
    acc = MetricsAccumulator()
    acc.add_events(trial())
    for tracker_id in (101, 102, 103, 104):
        acc.add_detection(tracker_id, is_sim_id=False)
    report = acc.report(120.0)
    assert report.totals.detected == 4 and report.totals.plan_executed == 3
    assert report.sr_percent == pytest.approx(75.0)


def test_every_spawned_piece_ends_in_one_bucket() -> None:
    events = trial() + [ev(0.0, EventKind.SPAWNED, 6, S), ev(80, EventKind.GRASPED, 6, S),
                        ev(0.0, EventKind.SPAWNED, 7, W), ev(81, EventKind.GRASPED, 7, W),
                        ev(82, EventKind.RELEASED, 7, W)]
    report = compute_metrics(events, [0, 1, 2, 3, 4], 120.0)
    t = report.totals
    assert (t.on_belt_at_end, t.held_at_end) == (1, 2)  # 3 missed only; 6 held, 7 falling
    assert t.spawned == 8 and t.unaccounted == 0
    assert all(c.unaccounted == 0 for c in report.by_material.values())
    assert report.rejected == {}


@pytest.mark.parametrize(('late', 'reason'), [
    (ev(90, EventKind.GRASPED, 42, S), Rejected.NOT_SPAWNED),
    (ev(90, EventKind.PLACED, 42, S, 'stone'), Rejected.NOT_SPAWNED),
    (ev(90, EventKind.SPAWNED, 0, S), Rejected.SPAWNED_TWICE),
    (ev(90, EventKind.SPAWNED, -5, S), Rejected.NOT_SPAWNED),
    (ev(90, EventKind.PLACED, 0, S, 'wood'), Rejected.AFTER_END),
    (ev(90, EventKind.GRASPED, 5, P), Rejected.AFTER_END),
    (ev(90, EventKind.RELEASED, 3, S), Rejected.RELEASED_WHILE_FREE),
])
def test_inputs_no_sim_would_send_are_rejected_by_reason(late: SimEvent,
                                                         reason: Rejected) -> None:
    clean = compute_metrics(trial(), [0, 1, 2, 3, 4], 120.0)
    acc = MetricsAccumulator()
    acc.add_events(trial())
    assert acc.add_event(late) is False
    for oid in (0, 1, 2, 3, 4):
        acc.add_detection(oid)
    report = acc.report(120.0)
    assert report.rejected == {reason.value: 1}
    assert report.totals == clean.totals  # nothing it said was counted


def test_a_second_grasp_of_a_held_piece_is_rejected() -> None:
    acc = MetricsAccumulator()
    acc.add_events([ev(0, EventKind.SPAWNED, 0, S), ev(1, EventKind.GRASPED, 0, S)])
    assert not acc.add_event(ev(2, EventKind.GRASPED, 0, S))
    acc.add_events([ev(3, EventKind.RELEASED, 0, S), ev(4, EventKind.GRASPED, 0, S)])
    report = acc.report(10.0)
    assert report.rejected == {Rejected.GRASPED_WHILE_HELD.value: 1}
    assert report.totals.held_at_end == 1


def test_fuzzed_detections_count_only_for_spawned_pieces() -> None:
    acc = MetricsAccumulator()
    acc.add_events(trial())
    for oid in [0, 1, *range(1000, 1500)]:
        acc.add_detection(oid)
    report = acc.report(120.0)
    assert report.totals.detected == 2
    assert report.rejected == {Rejected.DETECTED_NOT_SPAWNED.value: 500}
    tracker = MetricsAccumulator()
    tracker.add_events(trial())
    for oid in range(100, 400):
        tracker.add_detection(oid, is_sim_id=False)
    report = tracker.report(120.0)
    assert report.totals.detected == 6  # no more than were spawned
    assert report.rejected == {Rejected.DETECTIONS_BEYOND_SPAWNED.value: 294}


def test_buckets_are_the_fates() -> None:
    assert {f.value for f in Fate} == {
        'placed_correct', 'placed_wrong', 'dropped', 'fell_off_belt', 'pushed_into_bin',
        'left_belt', 'on_belt_at_end', 'held_at_end'}
