"""Tracking objects on a belt moving at known speed: one physical object, one stable id.

Between frames every track is predicted forward by ``v (t - t_last)`` along +x; observations
are associated with predictions by minimum total distance (Hungarian, scipy) inside a gate.
An unmatched observation starts a track; a track not seen for ``max_missed_frames`` frames,
or predicted past ``exit_x_m``, is dropped. A track is *reported* exactly once: the first frame
it is matched with an observation that is fully in view (not touching the image border).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Generic, TypeVar

import numpy as np
from scipy.optimize import linear_sum_assignment

from raapwaste_perception.errors import PerceptionConfigError, require_range

P = TypeVar('P')


class FrameIssue(Enum):
    """Why a frame or an observation was not used."""

    STAMP_NOT_INCREASING = 'stamp_not_increasing'
    """The frame's stamp is not later than the previous one (replayed or reordered frame)."""
    BAD_STAMP = 'bad_stamp'
    """The stamp is NaN or infinite."""
    BAD_OBSERVATION = 'bad_observation'
    """An observation's centroid is not finite."""


@dataclass(frozen=True)
class TrackerConfig:
    """Parameters of :class:`BeltTracker`.

    Attributes:
        speed_mps: Belt speed along +x.
        gate_m: Largest distance between prediction and observation for a match.
        max_missed_frames: Frames a track survives unseen (occlusion, a missed segmentation).
        exit_x_m: Tracks predicted beyond this x have left the view and are dropped.
    """

    speed_mps: float = 0.35
    gate_m: float = 0.04
    max_missed_frames: int = 3
    exit_x_m: float = math.inf

    def __post_init__(self) -> None:
        require_range('speed_mps', self.speed_mps, -10.0, 10.0)
        require_range('gate_m', self.gate_m, 1e-4, 10.0)
        require_range('max_missed_frames', self.max_missed_frames, 0, 10_000)
        if math.isnan(self.exit_x_m):
            raise PerceptionConfigError('exit_x_m must be a number (inf = never), got nan')


@dataclass(frozen=True)
class Observation(Generic[P]):
    """One segmented object in one frame, in the conveyor frame.

    Attributes:
        centroid_m: ``(x, y)``.
        fully_in_view: The object does not touch the image border.
        payload: Whatever the caller wants back with the report (e.g. the instance).
    """

    centroid_m: tuple[float, float]
    fully_in_view: bool
    payload: P


@dataclass
class _Track(Generic[P]):
    track_id: int
    x: float
    y: float
    t_s: float
    missed: int = 0
    reported: bool = False


@dataclass(frozen=True)
class Report(Generic[P]):
    """A track reported for the first (and only) time, with the observation that did it."""

    track_id: int
    observation: Observation[P]


@dataclass(frozen=True)
class TrackerUpdate(Generic[P]):
    """What one frame did: new reports, the id of every observation (same order as given,
    -1 when the observation was unusable), and counted issues."""

    reports: tuple[Report[P], ...]
    ids: tuple[int, ...]
    issues: Counter[FrameIssue] = field(default_factory=Counter)


class BeltTracker(Generic[P]):
    """Constant-velocity tracker for a belt; state lives here, the config is immutable."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self._tracks: list[_Track[P]] = []
        self._next_id = 1
        self._last_t: float | None = None

    @property
    def active_ids(self) -> tuple[int, ...]:
        return tuple(t.track_id for t in self._tracks)

    def predicted(self, t_s: float) -> dict[int, tuple[float, float]]:
        """Every live track's position predicted at ``t_s``."""
        v = self.config.speed_mps
        return {t.track_id: (t.x + v * (t_s - t.t_s), t.y) for t in self._tracks}

    def update(self, observations: Sequence[Observation[P]], t_s: float) -> TrackerUpdate[P]:
        """Associate one frame's observations; never raises on bad stamps or centroids."""
        issues: Counter[FrameIssue] = Counter()
        if not math.isfinite(t_s):
            issues[FrameIssue.BAD_STAMP] += 1
            return TrackerUpdate((), tuple(-1 for _ in observations), issues)
        if self._last_t is not None and t_s <= self._last_t:
            issues[FrameIssue.STAMP_NOT_INCREASING] += 1
            return TrackerUpdate((), tuple(-1 for _ in observations), issues)
        self._last_t = t_s
        valid = [i for i, o in enumerate(observations)
                 if all(math.isfinite(c) for c in o.centroid_m)]
        if len(valid) < len(observations):
            # only a real count: a zero entry would make a clean frame report an issue
            issues[FrameIssue.BAD_OBSERVATION] += len(observations) - len(valid)
        pred = self.predicted(t_s)
        tracks = list(self._tracks)  # the tracks alive before this frame
        ids = [-1] * len(observations)
        matched_tracks: set[int] = set()
        if tracks and valid:
            p = np.array([pred[t.track_id] for t in tracks])
            o = np.array([observations[i].centroid_m for i in valid])
            cost = np.linalg.norm(p[:, None, :] - o[None, :, :], axis=2)
            big = 1e6  # gate by a prohibitive cost, so the assignment stays rectangular
            rows, cols = linear_sum_assignment(np.where(cost <= self.config.gate_m, cost, big))
            for r, c in zip(rows, cols):
                if cost[r, c] <= self.config.gate_m:
                    ids[valid[c]] = tracks[r].track_id
                    matched_tracks.add(r)
        reports: list[Report[P]] = []
        by_id = {t.track_id: t for t in tracks}
        for i in valid:
            obs = observations[i]
            if ids[i] == -1:
                tr: _Track[P] = _Track(self._next_id, obs.centroid_m[0], obs.centroid_m[1], t_s)
                self._next_id += 1
                self._tracks.append(tr)
                ids[i] = tr.track_id
            else:
                tr = by_id[ids[i]]
                tr.x, tr.y, tr.t_s, tr.missed = obs.centroid_m[0], obs.centroid_m[1], t_s, 0
            if obs.fully_in_view and not tr.reported:
                tr.reported = True
                reports.append(Report(tr.track_id, obs))
        keep: list[_Track[P]] = []
        for k, t in enumerate(self._tracks):
            if k < len(tracks) and k not in matched_tracks:
                t.missed += 1
            gone = pred.get(t.track_id, (t.x, t.y))[0] > self.config.exit_x_m
            if t.missed <= self.config.max_missed_frames and not gone:
                keep.append(t)
        self._tracks = keep
        return TrackerUpdate(tuple(reports), tuple(ids), issues)
