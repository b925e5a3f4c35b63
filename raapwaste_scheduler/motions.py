"""The pick and place pipeline's plain records: the start state, each stage's result, a draft
plan, and what the pipeline needs of a collision world; and the pick's Cartesian paths relative
to the grasp, which the stages and the vectorised screens both follow.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from raapwaste_robots.collision import Pair
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.config import SchedulerConfig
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


@dataclass(frozen=True, eq=False)
class PlaceMotion:
    """Stages 5+6 result for one bin: above-bin state, descent (+ release) and retreat."""

    q_above: FloatArray
    approach: JointSamples
    release_t_s: float
    retreat: JointSamples | None
    in_passing: bool = False
    """The release may be commanded during the transfer (released from above the bin, with
    release in passing on): then ``approach`` is the dwell of a release at rest, the
    fallback, and the place may take no time after the transfer at all."""

    @property
    def duration_s(self) -> float:
        return self.approach.duration_s + (0.0 if self.retreat is None else
                                           self.retreat.duration_s)

    @property
    def floor_s(self) -> float:
        """The least time the place takes after the transfer (for the plan's lower bounds)."""
        return 0.0 if self.in_passing else self.duration_s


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
    """The plan's duration if the pre-place motion is free (with the gripper's dwell after it,
    when ``release`` is known), else a lower bound (a release in passing counted as taking no
    time)."""
    full_retreat: JointSamples | None = None
    """The whole lift to rest when ``retreat`` is its blended cut (the fallback if the moving
    transfer collides); None when ``retreat`` is the whole lift."""
    release: tuple[float | None, PlaceMotion] | None = None
    """The release in passing along ``pre_place`` (its command time and the place motion
    after it: :meth:`~raapwaste_scheduler.pipeline.PickPlacePipeline.release_in_passing`),
    when the draft's duration counts it; None when it does not."""


class ToolPath(NamedTuple):
    """A Cartesian path of the pick relative to its grasp pose: the sample times and the tool's
    offsets from the grasp at each (x along the belt, z up). Fixed by the parameters, so
    computed once."""

    t_s: FloatArray
    dx_m: list[float]
    dz_m: list[float]


class DescentEntry(NamedTuple):
    """Where the approach hands over to the descent onto the object: the pre-grasp."""

    lead_s: float
    """From the pre-grasp to contact (the descent's time left there), s."""
    dx_m: float
    """The pre-grasp's offset from the grasp along the belt (upstream: negative), m."""
    dz_m: float
    """The pre-grasp's height above the grasp, m."""
    into_s: float
    """How far into the descent (from its top) the pre-grasp lies, s."""


def descent_entry(config: SchedulerConfig) -> DescentEntry:
    """The pre-grasp on the descent: its top without blending, else the descent's state
    ``descent_blend_fraction`` of its time in, which the approach reaches moving (the tool
    need not stop above the object: the descent's own last part still meets it vertically)."""
    c = config
    into_s = c.descent_blend_fraction * c.descent_duration_s
    lead_s = c.descent_duration_s - into_s
    return DescentEntry(lead_s, -c.belt_speed_mps * lead_s, c.approach_height_m * (
        1.0 - float(tj.smoothstep5(np.array(into_s / c.descent_duration_s)))), into_s)


def tracking_path(config: SchedulerConfig, hold_s: float) -> ToolPath:
    """The descent onto the moving object from the pre-grasp (:func:`descent_entry`), then
    the tracking at belt speed for ``hold_s`` while the gripper closes."""
    c = config
    entry = descent_entry(c)
    t_s = tj.phase_times((entry.lead_s, hold_s), c.cartesian_dt_s)
    u = np.clip((t_s + entry.into_s) / c.descent_duration_s, 0.0, 1.0)
    dx = c.belt_speed_mps * (t_s - entry.lead_s)
    dz = c.approach_height_m * (1.0 - tj.smoothstep5(u))
    return ToolPath(t_s, dx.tolist(), dz.tolist())


def retreat_path(config: SchedulerConfig, hold_s: float) -> ToolPath:
    """The lift from the belt after a tracking of ``hold_s`` at grasp height."""
    c = config
    t_s = tj.phase_times((c.retreat_duration_s,), c.cartesian_dt_s)
    u = t_s / c.retreat_duration_s
    # The tool leaves at belt speed and decelerates to rest while it lifts: no jump in
    # velocity at the end of the tracking.
    dx = c.belt_speed_mps * (hold_s + c.retreat_duration_s *
                             tj.smoothstep5_complement_integral(u))
    dz = c.retreat_height_m * tj.smoothstep5(u)
    return ToolPath(t_s, dx.tolist(), dz.tolist())


def lifted(pose: FloatArray, dx_m: float, dz_m: float) -> FloatArray:
    """``pose`` moved by ``dx_m`` along the belt and ``dz_m`` up."""
    out = pose.copy()
    out[0, 3] += dx_m
    out[2, 3] += dz_m
    return out


def shifted(poses: FloatArray, dx_m: float, dz_m: float) -> FloatArray:
    """:func:`lifted` of many poses (m, 4, 4) at once (the same arithmetic, so the vectorised
    screens see the very poses the stages solve)."""
    out = poses.copy()
    out[:, 0, 3] += dx_m
    out[:, 2, 3] += dz_m
    return out
