"""The pick and place pipelines: every stage a separate function, the first failure kept.

Pick: (1) :meth:`PickPlacePipeline.reach` — workspace, IK within limits, collision-free;
(2) :meth:`~PickPlacePipeline.tracking` — descent onto the moving object and tracking at belt
speed while the gripper closes, and :meth:`~PickPlacePipeline.approach` — Ruckig from the start
state to the tracking's first state; (3) :meth:`~PickPlacePipeline.retreat`; (4)
:meth:`~PickPlacePipeline.synchronise` — the start delay. Place: (5)+(6)
:meth:`~PickPlacePipeline.place` (cached per bin) and (7)
:meth:`~PickPlacePipeline.pre_place` — direct Ruckig if collision-free, else OMPL.

Evaluation order is cheapest-first: the exact synchronisation test needs the approach duration,
but a cheap bound of it rejects the too-early projections right after stage 1; a retreat whose
end pose has no IK is rejected there too, before its paths are solved; and
:meth:`~PickPlacePipeline.placement_bound_s` bounds a plan from the retreat end's IK alone
(the pre-place motion dominates the spread of plan durations), before stage 1;
:meth:`~PickPlacePipeline.pre_place_floors_s` gives that bound (or part of it) for all
projections at once from the robot's optional vectorised ``partial_ik``;
:meth:`~PickPlacePipeline.workspace_screen` and :meth:`~PickPlacePipeline.surely_late` find,
as cheaply, the projections that surely fail the workspace or the synchronisation test (the
latter also counting the speed the tracking starts with: :mod:`raapwaste_scheduler.bounds`).

The stages' records (start state, reach, place motion, draft) are in
:mod:`raapwaste_scheduler.motions`; the plan's segments are cut from the stage motions by
:func:`raapwaste_scheduler.assembly.assemble_plan`.

Thread-safety: the pipeline holds only caches of immutable values (a dict store or lookup is
atomic in CPython); the robot model is pure and the collision checker must be re-entrant.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from raapwaste_robots.collision import GRASP_CONTACT
from raapwaste_robots.model import IKResult, RobotModel
from raapwaste_scheduler import bounds
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.assembly import assemble_plan
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.motions import CollisionChecker, Draft, PlaceMotion, Reach, StartState
from raapwaste_scheduler.records import (
    FloatArray,
    ManipulationPlan,
    PlanFailure,
    ProjectedGrasp,
    Stage,
)
from raapwaste_scheduler.trajectory import JointSamples

T = TypeVar('T')
_MISS = object()
"""A cache miss (None is a valid cached value)."""
_SPEED_WAVE = 3
"""Projections per object and pass of the tracking-speed test of
:meth:`PickPlacePipeline.surely_late` (the ones it rejects are an object's first one or two)."""


def _fail(stage: Stage, reason: str, pg: ProjectedGrasp | None = None) -> PlanFailure:
    if pg is None:
        return PlanFailure(stage, reason)
    return PlanFailure(stage, reason, pg.candidate.object_id, pg.t_s)


def _lifted(pose: FloatArray, dx_m: float, dz_m: float) -> FloatArray:
    out = pose.copy()
    out[0, 3] += dx_m
    out[2, 3] += dz_m
    return out


def _shifted(poses: FloatArray, dx_m: float, dz_m: float) -> FloatArray:
    """:func:`_lifted` of many poses (m, 4, 4) at once (the same arithmetic)."""
    out = poses.copy()
    out[:, 0, 3] += dx_m
    out[:, 2, 3] += dz_m
    return out


def stacked_grasps(pgs: Sequence[ProjectedGrasp]) -> FloatArray:
    """The projections' grasp poses as one (m, 4, 4) array, for the vectorised screens."""
    return np.array([pg.conveyor_T_grasp for pg in pgs], dtype=float).reshape(-1, 4, 4)


class PickPlacePipeline:
    """The stages over one robot, its collision world and the scheduler parameters."""

    def __init__(self, robot: RobotModel, collision: CollisionChecker,
                 config: SchedulerConfig) -> None:
        self.robot = robot
        self.collision = collision
        self.config = config
        grip = robot.gripper
        self.hold_s = max(config.tracking_duration_s, grip.grasp_close_s)
        self.release_s = max(config.release_duration_s, grip.release_open_s)
        self._track_offsets = self._tracking_offsets()
        self._head_weights = tj.start_derivative_weights(self._track_offsets[0])
        limits = robot.limits
        self._multi_turn = (limits.upper - limits.lower) >= 2.0 * math.pi
        self._lift_offsets = self._retreat_offsets()
        self._place: dict[str, PlaceMotion | PlanFailure] = {}
        self._place_s: dict[str, float | PlanFailure] = {}
        self._cache: dict[tuple[object, ...], object] = {}
        self._vouched: tuple[frozenset[int], tuple[ProjectedGrasp, ...]] = (frozenset(), ())
        """Projections whose workspace test :meth:`surely_inside` passed (by id), and them."""

    def clear_cache(self) -> None:
        """Forget the cached stage-1 results (the per-bin place motions are kept)."""
        self._cache.clear()

    # -- fixed durations ----------------------------------------------------------------------

    @property
    def pick_tail_s(self) -> float:
        """Descent + hold + retreat: fixed by the parameters."""
        c = self.config
        return c.descent_duration_s + self.hold_s + c.retreat_duration_s

    def bin_for(self, pg: ProjectedGrasp) -> str:
        """The target bin: the candidate's own, else its material's."""
        cand = pg.candidate
        return cand.target_bin or self.config.material_bins.get(cand.material, '')

    # -- stage 1 ------------------------------------------------------------------------------

    def _cached(self, kind: str, pg: ProjectedGrasp, compute: Callable[[], T]) -> T:
        """``compute()`` once per projected pose."""
        key = (kind, pg.candidate, round(pg.t_s / self.config.projection_step_s))
        hit = self._cache.get(key, _MISS)
        if hit is _MISS:
            hit = compute()
            if len(self._cache) > 50_000:  # bound memory on long runs
                self._cache.clear()
            self._cache[key] = hit
        return hit  # type: ignore[return-value]

    def pre_grasp(self, pg: ProjectedGrasp) -> FloatArray | PlanFailure:
        """(1, first half) The pre-grasp: above where the object is when the descent starts,
        in the workspace, with an IK solution within limits: the one nearest the robot's home,
        whatever the start state is. The nearest to the start state put picks
        made from above a bin in that bin's branch (a UR5e's shoulder turned by up to 160 deg):
        a third of the belt in reach from home was then refused (measured with
        ``bench/bench_cycle.py``'s pick map from each bin). Every pick in home's branch also
        keeps the multi-turn joints on home's turn.

        Cached per projected pose: the grid-aligned projections recur.
        """
        return self._cached('pre', pg, lambda: self._pre_grasp(pg))

    def _pre_pose(self, pg: ProjectedGrasp) -> FloatArray:
        c = self.config
        return _lifted(pg.conveyor_T_grasp, -c.belt_speed_mps * c.descent_duration_s,
                       c.approach_height_m)

    def _outside(self, pg: ProjectedGrasp) -> PlanFailure | None:
        """The grasp's first failure before any IK: non-finite, or the pre-grasp or grasp
        outside the workspace (cached per projected pose)."""
        if id(pg) in self._vouched[0]:
            return None
        return self._cached('outside', pg, lambda: self._outside_uncached(pg))

    def _outside_uncached(self, pg: ProjectedGrasp) -> PlanFailure | None:
        grasp = pg.conveyor_T_grasp
        if not np.all(np.isfinite(grasp)):
            return _fail(Stage.INPUT, 'non-finite grasp pose', pg)
        for label, pose in (('pre-grasp', self._pre_pose(pg)), ('grasp', grasp)):
            check = self.robot.workspace(pose)
            if not check.inside:
                why = check.reason.value if check.reason else 'outside'
                return _fail(Stage.WORKSPACE, f'{label} outside workspace: {why} '
                             f'{check.detail}'.rstrip(), pg)
        return None

    def workspace_screen(self, pgs: Sequence[ProjectedGrasp], grasps: FloatArray | None = None
                         ) -> NDArray[np.int8] | None:
        """The workspace test of stage 1 (grasp and pre-grasp) for many projections at once,
        from the robot's optional vectorised ``workspace_margins``: 1 where both surely pass
        (remembered: no scalar test for them later), -1 where one surely fails, 0 where only
        the scalar test can tell (near a boundary, or not a valid pose). None when the robot
        offers no such test. ``grasps``: :func:`stacked_grasps` of ``pgs``, if the caller has
        it."""
        margins = getattr(self.robot, 'workspace_margins', None)
        if margins is None or not pgs:
            return None
        if grasps is None:
            grasps = stacked_grasps(pgs)
        c = self.config
        pres = _shifted(grasps, -c.belt_speed_mps * c.descent_duration_s,  # as _pre_pose
                        c.approach_height_m)
        both = margins(np.concatenate([grasps, pres]))
        if both is None:
            return None
        with np.errstate(invalid='ignore'):
            least = np.fmin(both[:len(pgs)], both[len(pgs):])  # NaN only where both are
            unsure = np.isnan(both[:len(pgs)]) | np.isnan(both[len(pgs):])
            inside = ~unsure & (least > 1e-9)
            outside = least < -1e-9  # one pose surely outside (the other may be NaN)
        # by identity: the set holds the projections, so no id is reused while it is in use
        # (a later decision's set replaces it; the scalar test answers the rest)
        self._vouched = (frozenset(map(id, itertools.compress(pgs, inside.tolist()))),
                         tuple(pgs))
        return inside.astype(np.int8) - outside.astype(np.int8)

    def _retreat_end_ik(self, pg: ProjectedGrasp) -> IKResult:
        """Every IK solution of the retreat's end pose (cached per projected pose)."""
        return self._cached('retreat_end', pg, lambda: self.robot.ik(
            self._retreat_poses(pg, end_only=True)[-1]))

    def _pre_grasp(self, pg: ProjectedGrasp) -> FloatArray | PlanFailure:
        outside = self._outside(pg)
        if outside is not None:
            return outside
        pre_ik = self.robot.nearest_ik(self._pre_pose(pg), self.robot.home)
        if not pre_ik.reachable:
            return _fail(Stage.WORKSPACE, 'no IK for the pre-grasp: '
                         f'{pre_ik.reason.value if pre_ik.reason else ""}', pg)
        return pre_ik.solutions[0]

    def reach(self, pg: ProjectedGrasp) -> Reach | PlanFailure:
        """(1) Grasp and pre-grasp inside the workspace, with IK within limits (and the
        retreat's end pose with IK, or the retreat is bound to fail: reported as a retreat
        failure). Cached like :meth:`pre_grasp`. Their collision test is
        :meth:`reach_collision` (run lazily)."""
        return self._cached('reach', pg, lambda: self._reach(pg))

    def _reach(self, pg: ProjectedGrasp) -> Reach | PlanFailure:
        q_pre = self.pre_grasp(pg)
        if isinstance(q_pre, PlanFailure):
            return q_pre
        grasp_ik = self.robot.nearest_ik(pg.conveyor_T_grasp, q_pre)
        if not grasp_ik.reachable:
            return _fail(Stage.WORKSPACE, 'no IK for the grasp: '
                         f'{grasp_ik.reason.value if grasp_ik.reason else ""}', pg)
        q_grasp = grasp_ik.solutions[0]
        end_ik = self._retreat_end_ik(pg)
        if not end_ik.reachable:
            # The retreat's path ends on this pose: it would fail there, after the costly
            # tracking and retreat paths; say so now.
            why = end_ik.reason.value if end_ik.reason else 'unreachable'
            return _fail(Stage.RETREAT, f'no IK for the retreat end: {why} '
                         f'{end_ik.detail}'.rstrip(), pg)
        return Reach(q_pre, q_grasp, end_ik.solutions)

    def reach_collision(self, pg: ProjectedGrasp, reach: Reach) -> PlanFailure | None:
        """(1) The grasp (gripper allowed on the belt) and pre-grasp configurations are free."""
        if not self.collision.is_free(reach.q_grasp, GRASP_CONTACT):
            return _fail(Stage.WORKSPACE, 'grasp configuration in collision', pg)
        if not self.collision.is_free(reach.q_pre):
            return _fail(Stage.WORKSPACE, 'pre-grasp configuration in collision', pg)
        return None

    # -- stage 2 ------------------------------------------------------------------------------

    def _tracking_offsets(self) -> tuple[FloatArray, list[float], list[float]]:
        """Sample times of the descent and tracking, and the tool's offsets from the grasp
        (x along the belt, z up) at each: fixed by the parameters, so computed once."""
        c = self.config
        t_s = tj.phase_times((c.descent_duration_s, self.hold_s), c.cartesian_dt_s)
        u = np.clip(t_s / c.descent_duration_s, 0.0, 1.0)
        dx = c.belt_speed_mps * (t_s - c.descent_duration_s)
        dz = c.approach_height_m * (1.0 - tj.smoothstep5(u))
        return t_s, dx.tolist(), dz.tolist()

    def _tracking_path(self, pg: ProjectedGrasp,
                       count: int | None = None) -> tuple[FloatArray, list[FloatArray]]:
        t_s, dx, dz = self._track_offsets
        grasp = pg.conveyor_T_grasp
        return t_s[:count].copy(), [_lifted(grasp, x, z) for x, z in zip(dx[:count], dz[:count])]

    def tracking(self, pg: ProjectedGrasp, reach: Reach,
                 check_collision: bool = True) -> JointSamples | PlanFailure:
        """(2) Descent from the pre-grasp onto the moving object, then tracking at belt speed
        while the gripper closes: the Cartesian path along the object through nearest IK."""
        t_s, poses = self._tracking_path(pg)
        return self._cartesian(Stage.TRACKING, t_s, poses, reach.q_pre, pg, check_collision)

    def tracking_start(self, pg: ProjectedGrasp, reach: Reach) -> JointSamples | PlanFailure:
        """The tracking's first state (position, velocity, acceleration; one sample) from its
        first four samples only: second-order differences at the first sample use no others,
        so it equals the full path's (to round-off). Lets the approach and the exact
        synchronisation test run before the whole Cartesian path is solved (most drafts that
        fail, fail there)."""
        t_s, poses = self._tracking_path(pg, 4)
        # the first pose is the pre-grasp's, whose nearest IK from q_pre is q_pre
        qs = tj.ik_path(self.robot, poses, reach.q_pre, tj.MAX_IK_STEP_RAD, first_known=True)
        if isinstance(qs, str):
            return _fail(Stage.TRACKING, qs, pg)
        # the finite differences of differentiate() at the first sample, written out (two
        # small products instead of two np.gradient calls, in every draft)
        w1, w2 = self._head_weights
        qd = w1 @ qs
        first = JointSamples(t_s[:1], qs[:1], qd[:1], (w2 @ qd)[None, :])
        why = tj.limit_violation(first, self.robot.limits)  # only the first state is exact
        return first if why is None else _fail(Stage.TRACKING, why, pg)

    def approach(self, start_q: FloatArray, first: JointSamples,
                 pg: ProjectedGrasp | None = None) -> JointSamples | PlanFailure:
        """(2) Time-optimal jerk-limited motion from rest at ``start_q`` to the tracking's first
        state (position, velocity and acceleration, so the junction is smooth)."""
        c = self.config
        motion = tj.ruckig_motion(start_q, first.q[0], self.robot.limits, c.cartesian_dt_s,
                                  first.qd[0], first.qdd[0])
        if isinstance(motion, str):
            return _fail(Stage.APPROACH, motion, pg)
        return motion

    def _check_collision(self, stage: Stage, samples: JointSamples,
                         pg: ProjectedGrasp | None) -> PlanFailure | None:
        allowed = GRASP_CONTACT if stage is Stage.TRACKING else ()
        hit: float | None
        batch = getattr(self.collision, 'first_colliding', None)
        if batch is not None:  # all the samples' shape poses in one pass
            picked = tj.collision_samples(samples.t_s, self.config.collision_dt_s)
            index = batch(samples.q[picked], allowed)
            if index is None:
                return None
            hit = float(samples.t_s[picked[index]])
        else:
            hit = tj.first_collision(lambda q: self.collision.is_free(q, allowed), samples.t_s,
                                     samples.q, self.config.collision_dt_s)
            if hit is None:
                return None
        return _fail(stage, f'collision at {hit:.3f} s into the {stage.value} motion', pg)

    # -- stage 3 ------------------------------------------------------------------------------

    def _retreat_offsets(self) -> tuple[FloatArray, list[float], list[float]]:
        """Sample times of the retreat and the tool's offsets from the grasp at each (fixed by
        the parameters, so computed once)."""
        c = self.config
        t_s = tj.phase_times((c.retreat_duration_s,), c.cartesian_dt_s)
        u = t_s / c.retreat_duration_s
        # The tool leaves at belt speed and decelerates to rest while it lifts: no jump in
        # velocity at the end of the tracking.
        dx = c.belt_speed_mps * (self.hold_s + c.retreat_duration_s *
                                 tj.smoothstep5_complement_integral(u))
        dz = c.retreat_height_m * tj.smoothstep5(u)
        return t_s, dx.tolist(), dz.tolist()

    def _retreat_times(self) -> FloatArray:
        return self._lift_offsets[0].copy()

    def _retreat_poses(self, pg: ProjectedGrasp, end_only: bool = False) -> list[FloatArray]:
        _, dx, dz = self._lift_offsets
        grasp = pg.conveyor_T_grasp
        if end_only:
            return [_lifted(grasp, dx[-1], dz[-1])]
        return [_lifted(grasp, x, z) for x, z in zip(dx, dz)]

    def retreat(self, pg: ProjectedGrasp, q_from: FloatArray,
                check_collision: bool = True) -> JointSamples | PlanFailure:
        """(3) Lift from the belt, collision-checked on its samples."""
        return self._cartesian(Stage.RETREAT, self._retreat_times(), self._retreat_poses(pg),
                               q_from, pg, check_collision)

    def _cartesian(self, stage: Stage, t_s: FloatArray, poses: list[FloatArray],
                   q_ref: FloatArray, pg: ProjectedGrasp | None,
                   check_collision: bool = True) -> JointSamples | PlanFailure:
        qs = tj.ik_path(self.robot, poses, q_ref)
        if isinstance(qs, str):
            return _fail(stage, qs, pg)
        samples = tj.differentiate(t_s, qs)
        why = tj.limit_violation(samples, self.robot.limits, check_jerk=True)
        if why is not None:
            return _fail(stage, why, pg)
        if not check_collision:
            return samples
        return self._check_collision(stage, samples, pg) or samples

    # -- stage 4 ------------------------------------------------------------------------------

    def synchronise(self, pg: ProjectedGrasp, start: StartState,
                    approach_s: float) -> float | PlanFailure:
        """(4) The start delay making the tool reach the pre-grasp when the object is under
        it (descent_duration_s before the projected pick time); a failure if it is late."""
        t_arrive = pg.t_s - self.config.descent_duration_s
        delay = t_arrive - start.t_s - approach_s
        if delay < 0.0:
            return _fail(Stage.SYNCHRONISATION, f'approach takes {approach_s:.3f} s, object '
                         f'there in {t_arrive - start.t_s:.3f} s', pg)
        return delay

    # -- stages 5 and 6 -----------------------------------------------------------------------

    def place(self, bin_name: str) -> PlaceMotion | PlanFailure:
        """(5) The bin's place pose reachable and free; (6) descent into the bin, release,
        and (optionally) retreat. Cached per bin (it does not depend on the object)."""
        hit = self._place.get(bin_name)
        if hit is None:
            hit = self._place_uncached(bin_name)
            self._place[bin_name] = hit
        return hit

    def _place_uncached(self, bin_name: str) -> PlaceMotion | PlanFailure:
        c = self.config
        q_above = self.robot.place_configurations.get(bin_name)
        if q_above is None:
            return _fail(Stage.PLACE_POSE, f'unknown bin {bin_name!r} (robot has '
                         f'{sorted(self.robot.place_configurations)})')
        if not self.robot.limits.within(q_above):
            return _fail(Stage.PLACE_POSE, f'place configuration of {bin_name!r} out of limits')
        if not self.collision.is_free(q_above):
            return _fail(Stage.PLACE_POSE, f'place configuration of {bin_name!r} in collision')
        above = self.robot.fk(q_above)
        drop = _lifted(above, 0.0, -c.place_drop_height_m)
        if c.place_drop_height_m <= 0.0 or not self.robot.workspace(drop).inside:
            # the robot cannot go lower here (a delta at its floor): release from above
            hold = tj.phase_times((self.release_s,), c.cartesian_dt_s)
            still = np.repeat(q_above[None, :], len(hold), axis=0)
            return PlaceMotion(q_above, JointSamples(hold, still, np.zeros_like(still),
                                                     np.zeros_like(still)), 0.0, None)
        down, descent_s = self._place_descent(above, q_above, c.place_descent_duration_s)
        if isinstance(down, PlanFailure):
            return down
        up: JointSamples | None = None
        if c.place_retreat:  # the descent played backwards (without the release dwell)
            n = int(np.searchsorted(down.t_s, descent_s - 1e-9)) + 1
            t_d = down.t_s[n - 1]
            up = JointSamples(t_d - down.t_s[n - 1::-1], down.q[n - 1::-1],
                              -down.qd[n - 1::-1], down.qdd[n - 1::-1])
        return PlaceMotion(q_above, down, descent_s, up)

    def _place_descent(self, above: FloatArray, q_above: FloatArray,
                       descent_s: float) -> tuple[JointSamples | PlanFailure, float]:
        """The descent into the bin and the release dwell; slowed down (once) as much as the
        limits need: the bin's motions are computed once, so they may as well be feasible."""
        c = self.config
        for attempt in range(2):
            t_s = tj.phase_times((descent_s, self.release_s), c.cartesian_dt_s)
            u = np.clip(t_s / descent_s, 0.0, 1.0)
            poses = [_lifted(above, 0.0, -c.place_drop_height_m * float(s))
                     for s in tj.smoothstep5(u)]
            qs = tj.ik_path(self.robot, poses, q_above)
            if isinstance(qs, str):
                return _fail(Stage.PLACE_APPROACH, qs), descent_s
            scale = tj.time_scale_needed(tj.differentiate(t_s, qs), self.robot.limits)
            if scale <= 1.0 or attempt == 1:
                break
            descent_s *= scale * 1.05
        return self._cartesian(Stage.PLACE_APPROACH, t_s, poses, q_above, None), descent_s

    # -- stage 7 ------------------------------------------------------------------------------

    def pre_place(self, q_from: FloatArray, q_to: FloatArray,
                  pg: ProjectedGrasp | None = None) -> JointSamples | PlanFailure:
        """(7) Rest-to-rest motion from the pick retreat to above the bin: the direct
        time-optimal motion when its samples are free, else an OMPL path, timed after."""
        direct = self.direct_pre_place(q_from, q_to)
        if isinstance(direct, JointSamples) and \
                self._check_collision(Stage.PRE_PLACE, direct, pg) is None:
            return direct
        return self.planned_pre_place(q_from, q_to, pg)

    def direct_pre_place(self, q_from: FloatArray, q_to: FloatArray) -> JointSamples | str:
        """The straight, phase-synchronised time-optimal joint motion (not collision-checked)."""
        return tj.ruckig_motion(q_from, q_to, self.robot.limits, self.config.cartesian_dt_s,
                                straight=True)

    def planned_pre_place(self, q_from: FloatArray, q_to: FloatArray,
                          pg: ProjectedGrasp | None = None) -> JointSamples | PlanFailure:
        """An OMPL joint path around the obstacles, timed rest-to-rest per edge."""
        c = self.config
        from raapwaste_scheduler.planning import plan_joint_path, time_path  # OMPL: lazy

        failure = _fail(Stage.PRE_PLACE, 'no path', pg)
        for _ in range(3):  # a path validated at other points than our samples may graze
            path = plan_joint_path(self.robot.limits, self.collision.is_free, q_from, q_to,
                                   c.planner, c.planner_time_limit_s)
            if isinstance(path, str):
                return _fail(Stage.PRE_PLACE, f'direct motion collides; {path}', pg)
            timed = time_path(path, self.robot.limits, c.cartesian_dt_s)
            if isinstance(timed, str):
                return _fail(Stage.PRE_PLACE, timed, pg)
            bad = self._check_collision(Stage.PRE_PLACE, timed, pg)
            if bad is None:
                return timed
            failure = bad
        return failure

    # -- bounds and the whole pipeline ---------------------------------------------------------

    def place_duration_s(self, pg: ProjectedGrasp) -> float | PlanFailure:
        """Duration of the bin's place segments, or the failure of stage 5/6."""
        name = self.bin_for(pg)
        hit = self._place_s.get(name)
        if hit is None:  # once per bin: the free bound asks for every projection
            place = self.place(name)
            hit = self._place_s[name] = place if isinstance(place, PlanFailure) else \
                place.duration_s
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
            return [_fail(place.stage, place.reason, pg) for pg in pgs]
        t0_s, hold_s, retreat_s = start.t_s, self.hold_s, self.config.retreat_duration_s
        return [pg.t_s - t0_s + hold_s + retreat_s + place for pg in pgs]

    def refined_bound_s(self, pg: ProjectedGrasp, start: StartState) -> float | PlanFailure:
        """Stage 1 plus a bound of the pre-place motion (velocity/acceleration limits to the
        bin from every IK solution of the retreat's end) and of the approach (from rest)."""
        base = self.lower_bound_s(pg, start)
        if isinstance(base, PlanFailure):
            return base
        q_pre = self.pre_grasp(pg)
        if isinstance(q_pre, PlanFailure):
            return q_pre
        limits = self.robot.limits
        # cheapest rejection of the projections the robot cannot reach in time
        sync = self.synchronise(pg, start, tj.from_rest_jerk_bound_s(start.q, q_pre, limits))
        if isinstance(sync, PlanFailure):
            return sync
        reach = self.reach(pg)
        if isinstance(reach, PlanFailure):
            return reach
        place = self.place(self.bin_for(pg))
        if isinstance(place, PlanFailure):  # not reached: lower_bound_s saw it first
            return place
        return base + self._pre_place_bound_cached(pg, reach.retreat_bound_q, place)

    def placement_bound_s(self, pg: ProjectedGrasp, start: StartState) -> float | None:
        """A lower bound of the plan duration between :meth:`lower_bound_s` and
        :meth:`refined_bound_s`: the free bound plus the pre-place bound, from the retreat end's
        IK alone (no IK of the pick, no synchronisation test). It lets a search rank the
        candidates by what dominates their duration before paying for stage 1.

        None when a failure is already in sight (input, workspace, retreat end or place):
        :meth:`refined_bound_s` then finds and reports it in the pipeline's order."""
        base = self.lower_bound_s(pg, start)
        if isinstance(base, PlanFailure) or self._outside(pg) is not None:
            return None
        end = self._retreat_end_ik(pg)
        place = self.place(self.bin_for(pg))
        if not end.reachable or isinstance(place, PlanFailure):
            return None
        return base + self._pre_place_bound_cached(pg, end.solutions, place)

    def _pre_place_bound_cached(self, pg: ProjectedGrasp, retreat_qs: tuple[FloatArray, ...],
                                place: PlaceMotion) -> float:
        return self._cached('pre_place_bound', pg,
                            lambda: self._pre_place_bound_s(retreat_qs, place.q_above))

    def _pre_place_bound_s(self, retreat_qs: tuple[FloatArray, ...],
                           q_above: FloatArray) -> float:
        """The shortest rest-to-rest motion from any IK solution of the retreat's end to above
        the bin: the slowest joint's own time-optimal duration (Ruckig's per-joint minimum, in
        closed form for all solutions at once), least over the solutions."""
        if not retreat_qs:
            return 0.0
        qs = np.array(retreat_qs)
        # a multi-turn joint may end a turn away from this solution: use the wrapped distance
        d = np.where(self._multi_turn, (qs - q_above + math.pi) % (2.0 * math.pi) - math.pi,
                     qs - q_above)
        times = tj.min_rest_to_rest_joint_s(d, self.robot.limits)
        return float(np.min(np.max(times, axis=1)))

    def pre_place_floors_s(self, pgs: Sequence[ProjectedGrasp], grasps: FloatArray | None = None
                           ) -> tuple[FloatArray, NDArray[np.bool_]]:
        """IK-free lower bounds of the pre-place motion of many projections at once, from the
        joints the robot fixes in closed form at the retreat's end (its optional, vectorised
        ``partial_ik``: the UR5e's and the delta's whole IK) to above each object's bin; 0
        where it says nothing (a robot without ``partial_ik``, an unknown bin, a bad pose),
        +inf where the retreat's end surely has no IK (the plan would fail there).
        ``grasps``: :func:`stacked_grasps` of ``pgs``, if the caller has it.

        Returns:
            The bounds, never above the pre-place bound of :meth:`placement_bound_s` (each IK
            solution agrees with a row on its known joints, and no whole turn is counted);
            and per projection whether the bound is that one already (its best row is a whole
            joint state), so computing it again would add nothing.
        """
        out, exact = np.zeros(len(pgs)), np.zeros(len(pgs), dtype=bool)
        partial = getattr(self.robot, 'partial_ik', None)
        if partial is None or not pgs:
            return out, exact
        _, dx, dz = self._lift_offsets
        rows = partial(_shifted(stacked_grasps(pgs) if grasps is None else grasps, dx[-1],
                                dz[-1]))
        if rows is None or rows.shape[1] == 0:
            return out, exact
        # above the bin, looked up once per candidate (its k projections share it)
        unknown = np.full(rows.shape[2], math.nan)
        by_candidate: dict[int, FloatArray] = {}
        targets = []
        for pg in pgs:
            q_above = by_candidate.get(id(pg.candidate))
            if q_above is None:
                place = self.place(self.bin_for(pg))
                q_above = by_candidate[id(pg.candidate)] = \
                    unknown if isinstance(place, PlanFailure) else place.q_above
            targets.append(q_above)
        # joints first (dof, m, rows): the per-joint passes and the max over the joints are
        # then passes over whole contiguous blocks, not over short strided rows
        by_joint = np.ascontiguousarray(rows.transpose(2, 0, 1))
        d = by_joint - np.array(targets).T[:, :, None]
        with np.errstate(invalid='ignore'):
            # the wrapped distance: never more than any whole-turn variant's travel, less a
            # micro-unit: closed forms agree with the IK's to round-off, which the cube root
            # of a short move's time would magnify
            d = np.abs(bounds.wrapped(d))
            known = ~np.isnan(d)
            # fmax drops the NaNs: an unknown joint moves 0, so it bounds nothing
            times = tj.min_rest_to_rest_joint_s(np.fmax(d - 1e-6, 0.0), self.robot.limits,
                                                axis=0)
        per_row = np.max(times, axis=0)
        per_row[np.min(by_joint, axis=0) == math.inf] = math.inf  # a branch without solution
        best = np.argmin(per_row, axis=1)
        index = np.arange(len(pgs))
        return per_row[index, best], np.all(known[:, index, best], axis=0)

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
        out = np.zeros(len(pgs), dtype=bool)
        partial = getattr(self.robot, 'partial_ik', None)
        if partial is None or not pgs:
            return out
        if grasps is None:
            grasps = stacked_grasps(pgs)
        _, dx, dz = self._track_offsets  # the tracking's first pose is the pre-grasp
        rows = partial(_shifted(grasps, dx[0], dz[0]))
        if rows is None or rows.shape[1] == 0:
            return out
        lead_s = np.array([pg.t_s for pg in pgs]) - (self.config.descent_duration_s + start.t_s)
        # how far each joint gets in that time (a micro-unit more: Ruckig's round-off), once
        # per projection time
        times, which = np.unique(lead_s, return_inverse=True)
        reach = tj.from_rest_reach(times[None, :] + 1e-9, self.robot.limits, axis=0)[:, which]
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
        ids = np.array([pgs[i].candidate.object_id for i in alive.tolist()])
        by_object = np.lexsort((lead_s[alive], ids))  # each object's projections, in time
        order, ids = alive[by_object], ids[by_object]
        first = np.flatnonzero(np.concatenate(([True], ids[1:] != ids[:-1])))
        end = np.append(first[1:], len(order))
        _, dx, dz = self._track_offsets
        weights = self._head_weights[0][0]  # the first sample's velocity: weights @ q[:4]
        wave = np.arange(_SPEED_WAVE)
        while first.size:
            at = first[:, None] + wave
            inside = at < end[:, None]
            pick = order[at[inside]]
            more = self.robot.partial_ik(  # type: ignore[attr-defined]
                np.concatenate([_shifted(grasps[pick], dx[i], dz[i]) for i in (1, 2)]))
            if more is None:
                return
            late[pick] = bounds.late_at_speed(
                np.stack([rows[pick], more[:len(pick)], more[len(pick):]]), start.q,
                lead_s[pick], reach[:, pick], self.robot.limits,
                (float(weights[1]), float(weights[2])), tj.MAX_IK_STEP_RAD)
            # on with the objects whose last projection in this pass was late
            going = inside[:, -1].copy()
            going[going] = late[order[at[going, -1]]]
            first, end = first[going] + _SPEED_WAVE, end[going]

    def draft(self, pg: ProjectedGrasp, start: StartState,
              refined: float | None = None) -> Draft | PlanFailure:
        """Stages 1-6 and the direct pre-place motion with every limit checked, but the
        motions not yet collision-checked (the costliest part, left to :meth:`verify` for the
        candidates that can still win). The draft's duration bounds the plan's from below.

        Args:
            refined: :meth:`refined_bound_s` of ``pg`` and ``start`` when the caller has it
                (a bound, not a failure): not computed again.
        """
        bound = self.refined_bound_s(pg, start) if refined is None else refined
        if isinstance(bound, PlanFailure):  # stage 1, place stages, cheap sync test
            return bound
        reach = self.reach(pg)  # both cached by refined_bound_s
        place = self.place(self.bin_for(pg))
        if isinstance(reach, PlanFailure):
            return reach
        if isinstance(place, PlanFailure):
            return place
        head = self.tracking_start(pg, reach)
        if isinstance(head, PlanFailure):
            return head
        # The exact synchronisation test needs only the approach's duration: a late projection
        # (most failing drafts) is rejected before its approach is sampled. Same Ruckig input,
        # so the same duration and the same outcome as testing after the approach.
        approach_s = tj.ruckig_duration_s(start.q, head.q[0], self.robot.limits, head.qd[0],
                                          head.qdd[0])
        if not isinstance(approach_s, str):
            late = self.synchronise(pg, start, approach_s)
            if isinstance(late, PlanFailure):
                return late
        approach = self.approach(start.q, head, pg)
        if isinstance(approach, PlanFailure):
            return approach
        delay = self.synchronise(pg, start, approach.duration_s)
        if isinstance(delay, PlanFailure):
            return delay
        track = self.tracking(pg, reach, check_collision=False)
        if isinstance(track, PlanFailure):
            return track
        lift = self.retreat(pg, track.q[-1], check_collision=False)
        if isinstance(lift, PlanFailure):
            return lift
        direct = self.direct_pre_place(lift.q[-1], place.q_above)
        pre = direct if isinstance(direct, JointSamples) else None
        base = self.lower_bound_s(pg, start)
        if pre is not None:
            tail = pre.duration_s
        elif isinstance(base, PlanFailure):
            return base
        else:
            tail = bound - base  # the pre-place bound the planner's path cannot beat
        duration = (pg.t_s - self.config.descent_duration_s - start.t_s +
                    track.duration_s + lift.duration_s + tail + place.duration_s)
        return Draft(pg, start, reach, delay, approach, track, lift, pre, place, duration)

    def verify(self, draft: Draft, rule: str = '') -> ManipulationPlan | PlanFailure:
        """Collision checks of the draft's motions (approach, tracking, retreat, pre-place;
        the place motions were checked once per bin); an OMPL pre-place path when the direct
        one collides."""
        pg = draft.pg
        bad = self.reach_collision(pg, draft.reach)
        if bad is not None:
            return bad
        for stage, samples in ((Stage.TRACKING, draft.tracking), (Stage.APPROACH, draft.approach),
                               (Stage.RETREAT, draft.retreat)):
            bad = self._check_collision(stage, samples, pg)
            if bad is not None:
                return bad
        pre: JointSamples | PlanFailure
        if draft.pre_place is not None and \
                self._check_collision(Stage.PRE_PLACE, draft.pre_place, pg) is None:
            pre = draft.pre_place
        else:
            pre = self.planned_pre_place(draft.retreat.q[-1], draft.place.q_above, pg)
        if isinstance(pre, PlanFailure):
            return pre
        return assemble_plan(self.robot, self.config, self.bin_for(pg), pg, draft.start,
                             draft.delay_s, rule,
                             (draft.approach, draft.tracking, draft.retreat, pre), draft.place)

    def plan(self, pg: ProjectedGrasp, start: StartState, rule: str = '') -> \
            ManipulationPlan | PlanFailure:
        """Every stage for one projected grasp; the plan or the first failure."""
        draft = self.draft(pg, start)
        return draft if isinstance(draft, PlanFailure) else self.verify(draft, rule)
