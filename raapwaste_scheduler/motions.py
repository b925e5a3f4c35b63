"""The pick and place pipeline's plain records: the start state, each stage's result, a draft
plan, and what the pipeline needs of a collision world.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

from raapwaste_robots.collision import Pair
from raapwaste_scheduler.records import FloatArray, ProjectedGrasp
from raapwaste_scheduler.trajectory import JointSamples


class CollisionChecker(Protocol):
    """What the pipeline needs of a collision world (``raapwaste_robots`` CollisionWorld)."""

    def is_free(self, q: FloatArray, allowed: Sequence[Pair] = ()) -> bool:
        """True when the robot at ``q`` touches nothing in the cell but ``allowed`` pairs."""
        ...


class PerThreadChecker:
    """One collision world per thread, made by ``factory`` (fcl worlds are not thread-safe)."""

    def __init__(self, factory: Callable[[], CollisionChecker]) -> None:
        self._factory = factory
        self._local = threading.local()

    def is_free(self, q: FloatArray, allowed: Sequence[Pair] = ()) -> bool:
        world = getattr(self._local, 'world', None)
        if world is None:
            world = self._local.world = self._factory()
        return bool(world.is_free(q, allowed))

    def first_colliding(self, q_samples: FloatArray, allowed: Sequence[Pair] = ()
                        ) -> int | None:
        """The thread's world's ``first_colliding`` (or its ``is_free`` per sample)."""
        world = getattr(self._local, 'world', None)
        if world is None:
            world = self._local.world = self._factory()
        batch = getattr(world, 'first_colliding', None)
        if batch is not None:
            return batch(q_samples, allowed)  # type: ignore[no-any-return]
        for index, q in enumerate(q_samples):
            if not world.is_free(q, allowed):
                return index
        return None


@dataclass(frozen=True, eq=False)
class StartState:
    """The robot at rest at ``q`` from time ``t_s`` on (the request, or a plan's end)."""

    q: FloatArray
    t_s: float


@dataclass(frozen=True, eq=False)
class Reach:
    """Stage 1 result: the pre-grasp and grasp joint states of one projection."""

    q_pre: FloatArray
    q_grasp: FloatArray
    retreat_bound_q: tuple[FloatArray, ...]
    """Every IK solution of the retreat's end pose (for the pre-place bound)."""


@dataclass(frozen=True, eq=False)
class PlaceMotion:
    """Stages 5+6 result for one bin: above-bin state, descent (+ release) and retreat."""

    q_above: FloatArray
    approach: JointSamples
    release_t_s: float
    retreat: JointSamples | None

    @property
    def duration_s(self) -> float:
        return self.approach.duration_s + (0.0 if self.retreat is None else
                                           self.retreat.duration_s)


@dataclass(frozen=True, eq=False)
class Draft:
    """A plan whose motions are timed and within limits but not yet collision-checked."""

    pg: ProjectedGrasp
    start: StartState
    reach: Reach
    delay_s: float
    approach: JointSamples
    tracking: JointSamples
    retreat: JointSamples
    pre_place: JointSamples | None
    """The direct motion; None when Ruckig could not make it (the planner will)."""
    place: PlaceMotion
    duration_s: float
    """The plan's duration if the direct pre-place motion is free, else a lower bound."""
