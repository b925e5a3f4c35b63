"""Lower bounds of a plan's duration, and the screens a search runs before the pipeline's
stages: what lets the best-first search of :mod:`raapwaste_scheduler.evaluation` skip
candidates early, and run the costly stages only for those that could still win.

The bounds, each tighter than the one before: :meth:`PlanBounds.lower_bound_s` (the wait until
the object is there, the fixed pick tail, the bin's place motions);
:meth:`~PlanBounds.placement_bound_s`, plus the pre-place motion from the lift's IK alone, at
its take-over with the velocity there (that motion dominates the spread of plan durations);
:meth:`~PlanBounds.refined_bound_s`, after the pipeline's cheap tests
(:meth:`~raapwaste_scheduler.pipeline.PickPlacePipeline.reach_in_time`), with the transfer
from the lift's whole state. The draft's duration then bounds the plan's.

The screens, for all projections of a decision at once, from the robot's optional vectorised
closed forms (``workspace_margins``, ``partial_ik``): :meth:`~PlanBounds.workspace_screen` and
:meth:`~PlanBounds.surely_late` find the projections that surely fail the workspace or the
synchronisation test (the latter also counting the speed the tracking starts with:
:mod:`raapwaste_scheduler.bounds`); :meth:`~PlanBounds.pre_place_floors_s` gives the pre-place
bound (or part of it) without any IK.

The per-projection values are cached in the pipeline's cache (:meth:`~raapwaste_scheduler.
pipeline.PickPlacePipeline.cached`), shared with its stages.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from raapwaste_scheduler import bounds, take_over
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.motions import StartState, shifted
from raapwaste_scheduler.pipeline import PickPlacePipeline
from raapwaste_scheduler.records import FloatArray, PlanFailure, ProjectedGrasp

REFINED_POSES = 5
"""The lift's poses the refined bound takes by default: the tightest pre-place bound (with
blending, Ruckig's transfer from each of the lift's whole states where it takes over)."""
_SPEED_WAVE = 3
"""Projections per object and pass of the tracking-speed test of
:meth:`PlanBounds.surely_late` (the ones it rejects are an object's first one or two)."""


def stacked_grasps(pgs: Sequence[ProjectedGrasp]) -> FloatArray:
    """The projections' grasp poses as one (m, 4, 4) array, for the vectorised screens."""
    return np.array([pg.conveyor_T_grasp for pg in pgs], dtype=float).reshape(-1, 4, 4)


class PlanBounds:
    """The bounds and screens over one pipeline (its robot, parameters, stages and cache)."""

    def __init__(self, pipeline: PickPlacePipeline) -> None:
        self.pipeline = pipeline
        self._place_s: dict[str, float | PlanFailure] = {}

    # -- bounds -------------------------------------------------------------------------------

    def place_duration_s(self, pg: ProjectedGrasp) -> float | PlanFailure:
        """The least duration of the bin's place segments after the transfer
        (:attr:`~raapwaste_scheduler.motions.PlaceMotion.floor_s`), or the failure of stage
        5/6."""
        pipe = self.pipeline
        name = pipe.bin_for(pg)
        hit = self._place_s.get(name)
        if hit is None:  # once per bin: the free bound asks for every projection
            place = pipe.place(name)
            hit = self._place_s[name] = place if isinstance(place, PlanFailure) else \
                place.floor_s
        return hit

    def lower_bound_s(self, pg: ProjectedGrasp, start: StartState) -> float | PlanFailure:
        """Free bound of the plan duration: the wait until the object is there, the fixed
        pick tail and the bin's place segments (the pre-place motion counted as 0)."""
        return self.lower_bounds_s([pg], start)[0]

    def lower_bounds_s(self, pgs: Sequence[ProjectedGrasp], start: StartState
                       ) -> list[float] | list[PlanFailure]:
        """:meth:`lower_bound_s` of projections of one candidate (they share its bin, looked
        up once): the same values, or each projection's failure."""
        if not pgs:
            return []
        place = self.place_duration_s(pgs[0])
        if isinstance(place, PlanFailure):
            return [PlanFailure(place.stage, place.reason, pg.candidate.object_id, pg.t_s)
                    for pg in pgs]
        t0_s, hold_s = start.t_s, self.pipeline.hold_s
        retreat_s = self.pipeline.retreat_floor_s
        return [pg.t_s - t0_s + hold_s + retreat_s + place for pg in pgs]

    def refined_bound_s(self, pg: ProjectedGrasp, start: StartState,
                        poses: int = REFINED_POSES) -> float | PlanFailure:
        """The pipeline's cheap tests (:meth:`~raapwaste_scheduler.pipeline.PickPlacePipeline.
        reach_in_time`: stage 1, a bound of the approach from rest) passed, plus a bound of
        the pre-place motion from the states the lift can be in where it takes over
        (:meth:`~raapwaste_scheduler.pipeline.PickPlacePipeline.pre_place_bound_s` from
        ``poses`` of the lift's poses: by default the tightest, Ruckig's transfer from each
        state; a search that only ranks starts, as the look-ahead does, may take fewer)."""
        base = self.lower_bound_s(pg, start)
        if isinstance(base, PlanFailure):
            return base
        cheap = self.pipeline.reach_in_time(pg, start)
        if isinstance(cheap, PlanFailure):
            return cheap
        reach, place = cheap
        return base + self.pipeline.pre_place_bound_s(pg, place, poses)

    def placement_bound_s(self, pg: ProjectedGrasp, start: StartState,
                          poses: int = 3) -> float | None:
        """A lower bound of the plan duration between :meth:`lower_bound_s` and
        :meth:`refined_bound_s`: the free bound plus the pre-place bound from the lift's IK
        alone, at ``poses`` of its poses around the take-over (no IK of the pick, no
        synchronisation test; see :meth:`~raapwaste_scheduler.pipeline.PickPlacePipeline.
        pre_place_bound_s`). It lets a search rank the candidates by what dominates their
        duration before paying for stage 1.

        None when a failure is already in sight (input, workspace, the lift's end or
        take-over, or place):
        :meth:`refined_bound_s` then finds and reports it in the pipeline's order."""
        pipe = self.pipeline
        base = self.lower_bound_s(pg, start)
        if isinstance(base, PlanFailure) or pipe.workspace_failure(pg) is not None:
            return None
        end, take_over = pipe.retreat_end_ik(pg), pipe.take_over_ik(pg)
        place = pipe.place(pipe.bin_for(pg))
        if not (end.reachable and take_over.reachable) or isinstance(place, PlanFailure):
            return None
        return base + pipe.pre_place_bound_s(pg, place, poses)

    # -- vectorised screens -------------------------------------------------------------------

    def workspace_screen(self, pgs: Sequence[ProjectedGrasp], grasps: FloatArray | None = None
                         ) -> NDArray[np.int8] | None:
        """The workspace test of stage 1 (grasp and pre-grasp) for many projections at once,
        from the robot's optional vectorised ``workspace_margins``: 1 where both surely pass
        (vouched for to the pipeline: no scalar test for them later), -1 where one surely
        fails, 0 where only the scalar test can tell (near a boundary, or not a valid pose).
        None when the robot offers no such test. ``grasps``: :func:`stacked_grasps` of
        ``pgs``, if the caller has it."""
        pipe = self.pipeline
        margins = getattr(pipe.robot, 'workspace_margins', None)
        if margins is None or not pgs:
            return None
        if grasps is None:
            grasps = stacked_grasps(pgs)
        pres = shifted(grasps, pipe.entry.dx_m, pipe.entry.dz_m)  # the pre-grasps
        both = margins(np.concatenate([grasps, pres]))
        if both is None:
            return None
        with np.errstate(invalid='ignore'):
            least = np.fmin(both[:len(pgs)], both[len(pgs):])  # NaN only where both are
            unsure = np.isnan(both[:len(pgs)]) | np.isnan(both[len(pgs):])
            inside = ~unsure & (least > 1e-9)
            outside = least < -1e-9  # one pose surely outside (the other may be NaN)
        pipe.vouch_inside(list(itertools.compress(pgs, inside.tolist())))
        return inside.astype(np.int8) - outside.astype(np.int8)

    def pre_place_floors_s(self, pgs: Sequence[ProjectedGrasp], grasps: FloatArray | None = None
                           ) -> tuple[FloatArray, NDArray[np.bool_]]:
        """IK-free lower bounds of the pre-place motion of many projections at once, from the
        joints the robot fixes in closed form where the transfer takes over from the lift
        (its optional, vectorised ``partial_ik``: the UR5e's and the delta's whole IK) to
        above each object's bin, from the lift's velocity there when the transfer blends
        (:meth:`_moving_floors_s`); 0 where it says nothing (a robot without
        ``partial_ik``, an unknown bin, a bad pose), +inf where that pose surely has no IK
        (the plan would fail there). ``grasps``: :func:`stacked_grasps` of ``pgs``, if the
        caller has it.

        Returns:
            The bounds, never above the pre-place bound of :meth:`placement_bound_s` (each IK
            solution agrees with a row on its known joints, no whole turn is counted, and no
            velocity is better than the best); and per projection whether the bound is that
            one already (its best row is a whole joint state, with its velocity when the
            transfer blends), so computing it again would add nothing.
        """
        pipe = self.pipeline
        out, exact = np.zeros(len(pgs)), np.zeros(len(pgs), dtype=bool)
        partial = getattr(pipe.robot, 'partial_ik', None)
        if partial is None or not pgs:
            return out, exact
        _, dx, dz = pipe.retreat_path
        k = pipe.take_over_index
        rows = partial(shifted(stacked_grasps(pgs) if grasps is None else grasps, dx[k],
                               dz[k]))
        if rows is None or rows.shape[1] == 0:
            return out, exact
        # above the bin, looked up once per candidate (its k projections share it)
        unknown = np.full(rows.shape[2], math.nan)
        by_candidate: dict[int, FloatArray] = {}
        targets = []
        for pg in pgs:
            q_above = by_candidate.get(id(pg.candidate))
            if q_above is None:
                place = pipe.place(pipe.bin_for(pg))
                q_above = by_candidate[id(pg.candidate)] = \
                    unknown if isinstance(place, PlanFailure) else place.q_above
            targets.append(q_above)
        if pipe.retreat_blend_s > 0.0:
            per_row, known = self._moving_floors_s(grasps if grasps is not None else
                                                   stacked_grasps(pgs), rows, targets)
        else:
            # joints first (dof, m, rows): the per-joint passes and the max over the joints
            # are then passes over whole contiguous blocks, not over short strided rows
            by_joint = np.ascontiguousarray(rows.transpose(2, 0, 1))
            d = by_joint - np.array(targets).T[:, :, None]
            with np.errstate(invalid='ignore'):
                # the wrapped distance: never more than any whole-turn variant's travel, less
                # a micro-unit: closed forms agree with the IK's to round-off, which the cube
                # root of a short move's time would magnify
                d = np.abs(bounds.wrapped(d))
                known = ~np.isnan(d)
                # fmax drops the NaNs: an unknown joint moves 0, so it bounds nothing
                times = tj.min_rest_to_rest_joint_s(np.fmax(d - 1e-6, 0.0), pipe.robot.limits,
                                                    axis=0)
            per_row = np.max(times, axis=0)
            per_row[np.min(by_joint, axis=0) == math.inf] = math.inf  # no solution there
            known = known.transpose(1, 2, 0)
        best = np.argmin(per_row, axis=1)
        index = np.arange(len(pgs))
        return per_row[index, best], np.all(known[index, best], axis=-1)

    def _moving_floors_s(self, grasps: FloatArray, rows: FloatArray,
                         targets: list[FloatArray]) -> tuple[FloatArray, NDArray[np.bool_]]:
        """:meth:`pre_place_floors_s` of a blended transfer, per projection and row: from the
        row's position and the lift's velocity there (:func:`~raapwaste_scheduler.take_over.
        row_velocities`, from the rows of the samples around the take-over; at any velocity
        where that is not sure); and whether the row and its velocity are whole."""
        pipe = self.pipeline
        partial = pipe.robot.partial_ik  # type: ignore[attr-defined]
        t_s, dx, dz = pipe.retreat_path
        k = pipe.take_over_index
        around = [partial(shifted(grasps, dx[i], dz[i])) for i in (k - 1, k + 1)]
        if any(r is None or r.shape != rows.shape for r in around):
            qd = np.full_like(rows, math.nan)
        else:
            qd = take_over.row_velocities(around[0], rows, around[1], t_s[k - 1:k + 2])
        limits = pipe.robot.limits
        with np.errstate(invalid='ignore'):
            d = bounds.wrapped(np.array(targets)[:, None, :] - rows)
            known = ~np.isnan(d) & ~np.isnan(qd)
            # an unknown joint moves 0, so it bounds nothing; less a micro-unit of round-off
            d = np.where(np.isnan(d), 0.0, np.sign(d) * np.fmax(np.abs(d) - 1e-6, 0.0))
            # every joint may be a whole turn from the row (partial_ik's promise)
            times = take_over.joint_times_s(d, qd, limits,
                                            np.full(rows.shape[-1], 2.0 * math.pi))
        per_row = np.max(times, axis=-1)
        per_row[np.min(rows, axis=-1) == math.inf] = math.inf  # a branch without solution
        return per_row, known

    def surely_late(self, pgs: Sequence[ProjectedGrasp], start: StartState,
                    grasps: FloatArray | None = None) -> NDArray[np.bool_]:
        """Which projections surely fail the synchronisation test (or have no IK at the
        pre-grasp at all), whatever their IK, from the robot's optional vectorised
        ``partial_ik`` for all at once: from rest at the start, no joint state it allows at the
        pre-grasp is within reach (each joint alone, jerk-limited, any end velocity; unknown
        joints and whole turns not counted) by the time the object is there; or none is at the
        speed the tracking starts with
        (:func:`~raapwaste_scheduler.bounds.late_at_speed`, from the rows of the tracking's
        first three poses). That second test needs more IK rows, so it runs for each object's
        first projections that pass the first, in passes of :data:`_SPEED_WAVE` that go on
        while the last one tested is late (later ones have more time). False where it says
        nothing. ``grasps``: :func:`stacked_grasps` of ``pgs``, if the caller has it."""
        pipe = self.pipeline
        out = np.zeros(len(pgs), dtype=bool)
        partial = getattr(pipe.robot, 'partial_ik', None)
        if partial is None or not pgs:
            return out
        if grasps is None:
            grasps = stacked_grasps(pgs)
        _, dx, dz = pipe.tracking_path  # the tracking's first pose is the pre-grasp
        rows = partial(shifted(grasps, dx[0], dz[0]))
        if rows is None or rows.shape[1] == 0:
            return out
        lead_s = np.array([pg.t_s for pg in pgs]) - (pipe.entry.lead_s + start.t_s)
        # how far each joint gets in that time (a micro-unit more: Ruckig's round-off), once
        # per projection time
        times, which = np.unique(lead_s, return_inverse=True)
        reach = tj.from_rest_reach(times[None, :] + 1e-9, pipe.robot.limits, axis=0)[:, which]
        # joints first (dof, m, rows): reductions over the joints are then passes over whole
        # blocks (a float min or max over a short last axis costs ~10x more)
        by_joint = np.ascontiguousarray(rows.transpose(2, 0, 1))
        with np.errstate(invalid='ignore'):
            # less a micro-unit for the closed forms' round-off (see pre_place_floors_s); NaN
            # (unknown) is never beyond reach; a row without a solution (+inf) holds no plan,
            # and a pose without rows has no solution at all
            beyond = np.abs(bounds.wrapped(by_joint - start.q[:, None, None])) - 1e-6 > \
                reach[:, :, None]
        late = np.all(np.any(beyond, axis=0) | (np.min(by_joint, axis=0) == math.inf), axis=1)
        self._late_at_speed(pgs, grasps, rows, lead_s, reach, start, late)
        return late

    def _late_at_speed(self, pgs: Sequence[ProjectedGrasp], grasps: FloatArray,
                       rows: FloatArray, lead_s: FloatArray, reach: FloatArray,
                       start: StartState, late: NDArray[np.bool_]) -> None:
        """The tracking-speed test of :meth:`surely_late`, marking ``late`` in place."""
        alive = np.flatnonzero(~late)
        if alive.size == 0:
            return
        pipe = self.pipeline
        ids = np.array([pgs[i].candidate.object_id for i in alive.tolist()])
        by_object = np.lexsort((lead_s[alive], ids))  # each object's projections, in time
        order, ids = alive[by_object], ids[by_object]
        first = np.flatnonzero(np.concatenate(([True], ids[1:] != ids[:-1])))
        end = np.append(first[1:], len(order))
        _, dx, dz = pipe.tracking_path
        weights = pipe.head_weights[0][0]  # the first sample's velocity: weights @ q[:4]
        wave = np.arange(_SPEED_WAVE)
        while first.size:
            at = first[:, None] + wave
            inside = at < end[:, None]
            pick = order[at[inside]]
            more = pipe.robot.partial_ik(  # type: ignore[attr-defined]
                np.concatenate([shifted(grasps[pick], dx[i], dz[i]) for i in (1, 2)]))
            if more is None:
                return
            late[pick] = bounds.late_at_speed(
                np.stack([rows[pick], more[:len(pick)], more[len(pick):]]), start.q,
                lead_s[pick], reach[:, pick], pipe.robot.limits,
                (float(weights[1]), float(weights[2])), tj.MAX_IK_STEP_RAD)
            # on with the objects whose last projection in this pass was late
            going = inside[:, -1].copy()
            going[going] = late[order[at[going, -1]]]
            first, end = first[going] + _SPEED_WAVE, end[going]
