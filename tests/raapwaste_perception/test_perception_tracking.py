"""Belt tracker: stable ids, one report per object, missed frames, entries and exits."""

from __future__ import annotations

import math

import pytest

from raapwaste_perception.tracking import BeltTracker, FrameIssue, Observation, TrackerConfig

V = 0.35
DT = 1 / 15


def _frame(tracker, t, objects, view=(-0.3, 0.3), half=0.03):
    """objects: list of (name, x0, y): moving along +x; observed while overlapping ``view``."""
    obs = []
    for name, x0, y in objects:
        x = x0 + V * t
        if x + half < view[0] or x - half > view[1]:
            continue
        inside = view[0] <= x - half and x + half <= view[1]
        obs.append(Observation((x, y), inside, name))
    return obs, tracker.update(obs, t)


def test_moving_blobs_get_stable_ids_and_are_reported_once() -> None:
    tr = BeltTracker(TrackerConfig(speed_mps=V, exit_x_m=0.4))
    objects = [('a', -0.35, 0.0), ('b', -0.5, 0.1), ('c', -0.9, -0.1), ('d', -0.92, 0.05)]
    ids: dict[str, set[int]] = {}
    reports: list[str] = []
    for k in range(60):
        obs, upd = _frame(tr, k * DT, objects)
        for o, i in zip(obs, upd.ids):
            ids.setdefault(o.payload, set()).add(i)
        reports += [r.observation.payload for r in upd.reports]
    assert all(len(s) == 1 for s in ids.values()), ids
    assert len({next(iter(s)) for s in ids.values()}) == len(objects)
    assert sorted(reports) == ['a', 'b', 'c', 'd']


def test_report_waits_until_fully_in_view() -> None:
    tr = BeltTracker(TrackerConfig(speed_mps=V))
    first = tr.update([Observation((-0.29, 0.0), False, 'x')], 0.0)
    assert first.reports == ()
    second = tr.update([Observation((-0.29 + V * DT, 0.0), True, 'x')], DT)
    assert [r.track_id for r in second.reports] == list(first.ids)


def test_missed_frames_keep_the_id() -> None:
    tr = BeltTracker(TrackerConfig(speed_mps=V, max_missed_frames=3))
    a = tr.update([Observation((0.0, 0.0), True, 1)], 0.0).ids[0]
    for k in (1, 2, 3):
        tr.update([], k * DT)
    again = tr.update([Observation((V * 4 * DT, 0.0), True, 1)], 4 * DT)
    assert again.ids == (a,) and again.reports == ()


def test_track_dropped_after_too_many_misses_gives_a_new_id() -> None:
    tr = BeltTracker(TrackerConfig(speed_mps=V, max_missed_frames=1))
    a = tr.update([Observation((0.0, 0.0), True, 1)], 0.0).ids[0]
    tr.update([], DT)
    tr.update([], 2 * DT)
    b = tr.update([Observation((V * 3 * DT, 0.0), True, 1)], 3 * DT).ids[0]
    assert b != a


def test_objects_leaving_view_are_forgotten() -> None:
    tr = BeltTracker(TrackerConfig(speed_mps=V, exit_x_m=0.1, max_missed_frames=100))
    tr.update([Observation((0.09, 0.0), True, 1)], 0.0)
    tr.update([], 1.0)
    assert tr.active_ids == ()


def test_without_prediction_a_fast_belt_would_break_ids() -> None:
    # 0.35 m/s at 5 fps moves 70 mm a frame, beyond the 40 mm gate: prediction keeps the id
    tr = BeltTracker(TrackerConfig(speed_mps=V, gate_m=0.04))
    ids = {tr.update([Observation((V * t, 0.0), True, 1)], t).ids[0] for t in (0.0, 0.2, 0.4)}
    assert len(ids) == 1


@pytest.mark.parametrize('t2, issue', [(0.0, FrameIssue.STAMP_NOT_INCREASING),
                                        (-1.0, FrameIssue.STAMP_NOT_INCREASING),
                                        (math.nan, FrameIssue.BAD_STAMP)])
def test_bad_stamps_are_counted_not_raised(t2, issue) -> None:
    tr = BeltTracker(TrackerConfig())
    tr.update([Observation((0.0, 0.0), True, 1)], 0.0)
    upd = tr.update([Observation((0.0, 0.0), True, 1)], t2)
    assert upd.issues[issue] == 1 and upd.ids == (-1,)


def test_nan_observation_is_skipped() -> None:
    tr = BeltTracker(TrackerConfig())
    upd = tr.update([Observation((math.nan, 0.0), True, 1), Observation((0.0, 0.0), True, 2)],
                    0.0)
    assert upd.ids[0] == -1 and upd.ids[1] > 0
    assert upd.issues[FrameIssue.BAD_OBSERVATION] == 1


def test_a_clean_frame_reports_no_issue() -> None:
    # a zero count in the Counter made the node log bad_observation for every good frame
    tr = BeltTracker(TrackerConfig())
    assert not tr.update([Observation((0.0, 0.0), True, 1)], 0.0).issues
    assert not tr.update([], 0.1).issues


def test_bad_config_raises() -> None:
    with pytest.raises(ValueError, match='gate_m'):
        TrackerConfig(gate_m=0.0)
