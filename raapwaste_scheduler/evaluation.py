"""What a scheduling rule works with: the candidates of one decision and lazy searches over
the pipeline (first feasible in a given order; plans by increasing duration, best-first).

The best-first search keeps every projected grasp in a heap keyed by a lower bound of its plan
duration, refined in levels (free bound, with the pre-place bound of what the robot's closed
forms give for all projections at once; plus the pre-place bound from the lift's IK around
where the transfer takes over, which dominates the duration's spread and needs no IK of the
pick, skipped where the closed forms gave it already; after stage 1 and the cheap
synchronisation test, with the transfer from the lift's whole state; a draft, every
motion timed within limits but not collision-checked; the verified plan). A plan popped from
the heap is no longer than anything left, so the search is exact while running the costly
stages only for candidates that could still win. Before the heap, vectorised screens of all
projections at once (the robot's optional ``workspace_margins`` and ``partial_ik``, the grasp
poses stacked once) send the ones that surely fail the workspace or the synchronisation test
(at the speed the tracking starts with) to the end (they can never be planned; an exhaustive
search still reports them). The draft of a refined entry does not run the cheap tests of its
refinement again. The bounds and screens are :class:`~raapwaste_scheduler.screens.PlanBounds`.
"""

from __future__ import annotations

import functools
import heapq
import itertools
import math
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from raapwaste_scheduler.motions import Draft, StartState
from raapwaste_scheduler.records import (
    GraspCandidate,
    ManipulationPlan,
    PlanFailure,
    ProjectedGrasp,
    Stage,
)
from raapwaste_scheduler.screens import PlanBounds, stacked_grasps

# Levels of an entry of the best-first heap, each bound tighter than the one before.
FREE = 0
"""The free bound: wait until the object is there, fixed pick tail, the bin's place motions;
plus the pre-place motion of the joints the robot fixes in closed form (vectorised over all
projections: a delta's wrist, the UR5e's whole IK)."""
PLACED = 1
"""Plus the pre-place bound, from the lift's IK alone (or the robot's closed form)."""
REFINED = 2
"""Stage 1 passed (pick IK) and the cheap synchronisation test."""
DRAFTED = 3
"""Every motion timed within limits, not yet collision-checked."""
PLANNED = 4
"""The verified plan."""

T = TypeVar('T')
R = TypeVar('R')
Mapper = Callable[[Callable[[T], R], Sequence[T]], list[R]]


def serial_map(fn: Callable[[T], R], items: Sequence[T]) -> list[R]:
    """The default mapper: one after the other."""
    return [fn(item) for item in items]


@dataclass(frozen=True)
class ObjectCandidates:
    """One queued object and its k projections (time order)."""

    arrival: int
    candidate: GraspCandidate
    projections: tuple[ProjectedGrasp, ...]


class Evaluator:
    """Runs the pipeline for one decision, with the bounds over it, and counts what it did."""

    def __init__(self, bounds: PlanBounds, start: StartState,
                 objects: Sequence[ObjectCandidates], rule: str,
                 mapper: Mapper = serial_map, batch: int = 1) -> None:
        self.bounds = bounds
        self.pipeline = bounds.pipeline
        self.start = start
        self.objects = list(objects)
        self.rule = rule
        self.batch = max(1, batch)
        self._map = mapper
        self.bounds_evaluated = 0
        self.candidates_evaluated = 0
        self.plans_verified = 0
        self.failures: Counter[Stage] = Counter()
        self.first_failures: dict[int, PlanFailure] = {}
        self.stage_time_s: dict[str, float] = defaultdict(float)

    @property
    def tool_position(self) -> np.ndarray:
        """TCP position of the start state (for the distance rules)."""
        return self.pipeline.robot.fk(self.start.q)[:3, 3]

    def _failed(self, failure: PlanFailure) -> None:
        self.failures[failure.stage] += 1
        if failure.object_id is not None:
            self.first_failures.setdefault(failure.object_id, failure)

    def _timed(self, label: str, fn: Callable[[], R]) -> R:
        t0 = time.perf_counter()
        try:
            return fn()
        finally:
            self.stage_time_s[label] += time.perf_counter() - t0

    def evaluate_many(self, pgs: Sequence[ProjectedGrasp]) -> list[ManipulationPlan |
                                                                      PlanFailure]:
        """The whole pipeline for each projection (in parallel when the mapper is)."""
        pipe, start, rule = self.pipeline, self.start, self.rule
        results = self._timed('pipeline', lambda: self._map(
            lambda pg: pipe.plan(pg, start, rule), pgs))
        self.candidates_evaluated += len(pgs)
        for result in results:
            if isinstance(result, PlanFailure):
                self._failed(result)
        return results

    def first_feasible(self, objects: Iterable[ObjectCandidates]) -> ManipulationPlan | None:
        """The first plan in the given object order, projections in time order; early exit."""
        for obj in objects:
            for i in range(0, len(obj.projections), self.batch):
                for result in self.evaluate_many(obj.projections[i:i + self.batch]):
                    if isinstance(result, ManipulationPlan):
                        return result
        return None

    def by_duration(self, objects: Iterable[ObjectCandidates] | None = None) -> \
            Iterator[ManipulationPlan]:
        """Each object's shortest plan, in increasing duration, computed lazily (exact)."""
        seq = itertools.count()
        start, pipe, bounds = self.start, self.pipeline, self.bounds
        t0 = time.perf_counter()
        bounded: list[tuple[float, ProjectedGrasp]] = []
        for obj in self.objects if objects is None else objects:
            free = bounds.lower_bounds_s(obj.projections, start)  # each, or each one's failure
            if free and isinstance(free[0], PlanFailure):
                for failure in free:
                    self._failed(failure)  # type: ignore[arg-type]
            else:
                bounded.extend(zip(free, obj.projections))  # type: ignore[arg-type]
        pgs = [pg for _, pg in bounded]
        # the vectorised screens: a projection surely outside the workspace, or whose approach
        # surely cannot make it in time, can never be planned: it goes last (reported only if
        # the search gets that far); one the workspace screen cannot vouch for goes straight
        # to the refinement, which tells (no placement bound first)
        grasps = stacked_grasps(pgs)  # once for the three screens
        screen = bounds.workspace_screen(pgs, grasps)
        unsure = np.zeros(len(pgs), dtype=bool) if screen is None else screen == 0
        keep = np.arange(len(pgs)) if screen is None else np.flatnonzero(screen >= 0)
        keep = keep[~bounds.surely_late([pgs[i] for i in keep.tolist()], start, grasps[keep])]
        # the IK-free pre-place bound for the others, all at once; where it is the placement
        # bound already, the entry starts at that level
        floors, exact = np.full(len(pgs), math.inf), np.ones(len(pgs), dtype=bool)
        floors[keep], exact[keep] = bounds.pre_place_floors_s([pgs[i] for i in keep.tolist()],
                                                              grasps[keep])
        exact |= unsure
        heap: list[tuple[float, int, int, object]] = [
            (bound + floor, PLACED if whole else FREE, next(seq), pg)
            for (bound, pg), floor, whole in zip(bounded, floors.tolist(), exact.tolist())]
        heapq.heapify(heap)
        self.stage_time_s['bound'] += time.perf_counter() - t0

        def refine(pg: ProjectedGrasp, value: float) -> None:
            self.bounds_evaluated += 1
            refined = self._timed('refine', lambda: bounds.refined_bound_s(pg, start))
            if isinstance(refined, PlanFailure):
                self._failed(refined)
            else:  # the draft skips the cheap tests the refinement ran
                heapq.heappush(heap, (max(refined, value), REFINED, next(seq), pg))

        done: set[int] = set()
        while heap:
            value, level, _, item = heapq.heappop(heap)
            if level == PLANNED:
                assert isinstance(item, ManipulationPlan)
                if item.object_id not in done:
                    done.add(item.object_id)
                    yield item
                continue
            pg = item.pg if isinstance(item, Draft) else item
            assert isinstance(pg, ProjectedGrasp)
            if pg.candidate.object_id in done:
                continue
            if level == FREE:
                placed = self._timed('place_bound',
                                     functools.partial(bounds.placement_bound_s, pg, start))
                if placed is None:  # a failure in sight: the refinement reports it
                    refine(pg, value)
                else:
                    heapq.heappush(heap, (max(placed, value), PLACED, next(seq), pg))
            elif level == PLACED:
                refine(pg, value)
            elif level == REFINED:
                batch = [pg]
                while heap and len(batch) < self.batch and heap[0][1] == REFINED:
                    batch.append(heapq.heappop(heap)[3])  # type: ignore[arg-type]
                self.candidates_evaluated += len(batch)
                drafts = self._timed('draft', functools.partial(
                    self._map, lambda entry: pipe.draft(entry, start, screened=True), batch))
                for draft in drafts:
                    if isinstance(draft, PlanFailure):
                        self._failed(draft)
                    else:
                        heapq.heappush(heap, (max(draft.duration_s, value), DRAFTED, next(seq),
                                              draft))
            else:
                assert isinstance(item, Draft)
                self.plans_verified += 1
                plan = self._timed('verify', functools.partial(pipe.verify, item, self.rule))
                if isinstance(plan, PlanFailure):
                    self._failed(plan)
                else:
                    heapq.heappush(heap, (plan.duration_s, PLANNED, next(seq), plan))
