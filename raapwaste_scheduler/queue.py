"""The queue Q of grasp candidates, in arrival order, with temporal filtering.

An update of an object (same ``object_id``) replaces its grasp but keeps its arrival rank, so
FIFO means "the object seen first". Objects handed out in a plan are *claimed* and ignored
until released, so the perception's later updates of an object being picked do not plan it
twice. A claim keeps the object's last grasp: a plan dropped without sorting its object (it
never started, or its grasp missed) releases the claim, and the object is queued again as
last seen, in its old rank (the camera, upstream, may see it no more). Claims are forgotten
by the same age rule as the queue. Thread-safe: the node pushes from its subscription while a
decision runs.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from enum import Enum

from raapwaste_scheduler.records import GraspCandidate


class PushOutcome(Enum):
    """What became of a pushed candidate."""

    ADDED = 'added'
    """A new object entered the queue."""
    UPDATED = 'updated'
    """It replaced the grasp of an object already queued."""
    REJECTED = 'rejected'
    """Unusable (non-finite numbers) or claimed; see the reason."""


@dataclass(frozen=True)
class PushResult:
    """The outcome of one push and, when rejected, why."""

    outcome: PushOutcome
    reason: str = ''


@dataclass(frozen=True)
class Pruned:
    """A candidate removed by temporal filtering, and why."""

    candidate: GraspCandidate
    reason: str


class GraspQueue:
    """Candidates by arrival; an update replaces, stale ones are pruned on every decision."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._items: dict[int, tuple[int, GraspCandidate]] = {}  # id -> (arrival, candidate)
        # id -> (arrival, candidate) as when claimed; None: claimed without being queued
        self._claimed: dict[int, tuple[int, GraspCandidate] | None] = {}
        self._arrivals = 0

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)

    def push(self, candidate: GraspCandidate) -> PushResult:
        """Add or update a candidate; never raises on bad numbers."""
        if not candidate.is_finite():
            return PushResult(PushOutcome.REJECTED,
                              f'object {candidate.object_id}: non-finite grasp pose or time')
        with self._lock:
            if candidate.object_id in self._claimed:
                return PushResult(PushOutcome.REJECTED,
                                  f'object {candidate.object_id} is claimed by a plan')
            old = self._items.get(candidate.object_id)
            if old is not None:
                self._items[candidate.object_id] = (old[0], candidate)
                return PushResult(PushOutcome.UPDATED)
            self._items[candidate.object_id] = (self._arrivals, candidate)
            self._arrivals += 1
            return PushResult(PushOutcome.ADDED)

    def snapshot(self) -> list[tuple[int, GraspCandidate]]:
        """``(arrival rank, candidate)`` pairs, oldest first."""
        with self._lock:
            return sorted(self._items.values(), key=lambda item: item[0])

    def prune(self, t_s: float, max_age_s: float, belt_speed_mps: float,
              downstream_x_m: float) -> list[Pruned]:
        """Remove candidates older than ``max_age_s`` or whose grasp at ``t_s`` lies beyond
        ``downstream_x_m`` (past the workspace); return what was removed and why. Claims
        older than ``max_age_s`` are forgotten too (no update of them can come any more)."""
        pruned: list[Pruned] = []
        with self._lock:
            for object_id, item in list(self._claimed.items()):
                if item is not None and t_s - item[1].t_detect_s > max_age_s:
                    del self._claimed[object_id]
            for object_id, (_, cand) in list(self._items.items()):
                age_s = t_s - cand.t_detect_s
                x_m = cand.x_at(t_s, belt_speed_mps)
                if age_s > max_age_s:
                    reason = f'object {object_id}: {age_s:.2f} s old > max_age_s {max_age_s}'
                elif x_m > downstream_x_m:
                    reason = (f'object {object_id}: x {x_m:.3f} m passed the workspace end '
                              f'{downstream_x_m:.3f} m')
                else:
                    continue
                del self._items[object_id]
                pruned.append(Pruned(cand, reason))
        return pruned

    def claim(self, object_id: int) -> None:
        """Take an object out of the queue for a plan; later updates of it are ignored."""
        with self._lock:
            item = self._items.pop(object_id, None)
            if item is not None or object_id not in self._claimed:
                self._claimed[object_id] = item

    def release(self, object_id: int) -> bool:
        """Forget a claim (its plan was dropped, the object not sorted): the object is queued
        again with its grasp when claimed, in its old rank (the next update replaces it as
        usual). False when it was not claimed, or claimed without a grasp (then the claim is
        only forgotten)."""
        with self._lock:
            item = self._claimed.pop(object_id, None)
            if item is None:
                return False
            self._items.setdefault(object_id, item)
            return True

    def clear(self) -> None:
        """Drop every candidate and claim."""
        with self._lock:
            self._items.clear()
            self._claimed.clear()
