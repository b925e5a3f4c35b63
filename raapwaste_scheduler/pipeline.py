"""The pick and place pipelines: every stage a separate function, the first failure kept.

Pick: (1) :meth:`PickPlacePipeline.reach` — workspace, IK within limits, collision-free;
(2) :meth:`~PickPlacePipeline.tracking` — descent onto the moving object and tracking at belt
speed while the gripper closes, and :meth:`~PickPlacePipeline.approach` — Ruckig from the start
state to the tracking's first state; (3) :meth:`~PickPlacePipeline.retreat`; (4)
:meth:`~PickPlacePipeline.synchronise` — the start delay. Place: (5)+(6)
:meth:`~PickPlacePipeline.place` (cached per bin) and (7)
:meth:`~PickPlacePipeline.pre_place` — direct Ruckig if collision-free, else OMPL.

Evaluation order is cheapest-first (:meth:`~PickPlacePipeline.reach_in_time`): the exact
synchronisation test needs the approach duration, but a cheap bound of it rejects the
too-early projections right after the pre-grasp's IK; a retreat whose end pose has no IK is
rejected in stage 1 too, before its paths are solved. :meth:`~PickPlacePipeline.draft` times
every motion within limits, :meth:`~PickPlacePipeline.verify` collision-checks them, and
:meth:`~PickPlacePipeline.plan` does both. The lower bounds of a plan's duration and the
vectorised screens a search runs before the stages are :class:`raapwaste_scheduler.screens.
PlanBounds`, over a pipeline and its caches.

The stages' records (start state, reach, place motion, draft) and the pick's Cartesian paths
are in :mod:`raapwaste_scheduler.motions`; the plan's segments are cut from the stage motions
by :func:`raapwaste_scheduler.assembly.assemble_plan`.

Thread-safety: the pipeline holds only caches of immutable values (a dict store or lookup is
atomic in CPython); the robot model is pure and the collision checker must be re-entrant.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np

from raapwaste_robots.collision import GRASP_CONTACT
from raapwaste_robots.model import CellDescription, IKResult, RobotModel
from raapwaste_scheduler import bounds, take_over
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.assembly import assemble_plan
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.motions import (
    CollisionChecker,
    Draft,
    PlaceMotion,
    Reach,
    StartState,
    descent_entry,
    lifted,
    retreat_path,
    tracking_path,
)
from raapwaste_scheduler.records import (
    FloatArray,
    ManipulationPlan,
    PlanFailure,
    ProjectedGrasp,
    Stage,
)
from raapwaste_scheduler.release import Opening, release_command_s
from raapwaste_scheduler.trajectory import JointSamples

T = TypeVar('T')
_MISS = object()
"""A cache miss (None is a valid cached value)."""
_SWEEP_STEPS = 25
"""Grid steps between two sweeps of the per-projection cache (5 s at 0.2 s)."""
_CACHE_MAX = 50_000
"""Entries past which the per-projection cache is dropped whole, whatever their times."""


def _fail(stage: Stage, reason: str, pg: ProjectedGrasp | None = None) -> PlanFailure:
    """A stage's failure, for ``pg`` when given (its object and projection time)."""
    if pg is None:
        return PlanFailure(stage, reason)
    return PlanFailure(stage, reason, pg.candidate.object_id, pg.t_s)


class PickPlacePipeline:
    """The stages over one robot, its collision world and the scheduler parameters."""

    def __init__(self, robot: RobotModel, collision: CollisionChecker,
                 config: SchedulerConfig, cell: CellDescription | None = None) -> None:
        """``cell``: the bins' openings, for a release in passing (without it, or with
        ``release_in_passing`` off, every release is at rest above the bin)."""
        self.robot = robot
        self.collision = collision
        self.config = config
        grip = robot.gripper
        self.hold_s = max(config.tracking_duration_s, grip.grasp_close_s)
        self.release_s = max(config.release_duration_s, grip.release_open_s)
        self.entry = descent_entry(config)
        """The pre-grasp on the descent, where the approach ends."""
        self.tracking_path = tracking_path(config, self.hold_s)
        self.retreat_path = retreat_path(config, self.hold_s)
        self.head_weights = tj.start_derivative_weights(self.tracking_path.t_s)
        """:func:`~raapwaste_scheduler.trajectory.start_derivative_weights` of the tracking."""
        limits = robot.limits
        self._multi_turn = (limits.upper - limits.lower) >= 2.0 * math.pi
        self._place: dict[str, PlaceMotion | PlanFailure] = {}
        self._openings = {name: Opening.of(cell, name) for name in cell.bins} \
            if cell is not None and config.release_in_passing else {}
        self._cache: dict[tuple[str, object, int], object] = {}  # (kind, grasp, grid index)
        self._cache_from = -math.inf  # projection grid index of the oldest entry kept
        self._vouched: tuple[frozenset[int], tuple[ProjectedGrasp, ...]] = (frozenset(), ())
        """Projections whose workspace test :meth:`vouch_inside` took as passed (by id), and
        them."""

    def clear_cache(self) -> None:
        """Forget the cached per-projection results (the per-bin place motions are kept)."""
        self._cache.clear()

    @property
    def oldest_cached_t_s(self) -> float:
        """The earliest projection time with cached results (inf: none)."""
        oldest = min((key[2] for key in self._cache), default=None)
        return math.inf if oldest is None else oldest * self.config.projection_step_s

    def forget_before(self, t_s: float) -> None:
        """Forget the results of projections before ``t_s``: no plan can pick there any more.
        Swept at most once per ``_SWEEP_STEPS`` grid steps, so a decision pays nothing."""
        index = math.floor(t_s / self.config.projection_step_s)
        if index < self._cache_from + _SWEEP_STEPS:
            return
        self._cache = {key: value for key, value in self._cache.items()
                       if key[2] >= index}
        self._cache_from = index

    def cached(self, kind: str, pg: ProjectedGrasp, compute: Callable[[], T]) -> T:
        """``compute()`` once per projected pose and ``kind``: one cache for the stages and
        the bounds (the grid-aligned projections recur from decision to decision)."""
        key = (kind, pg.candidate, round(pg.t_s / self.config.projection_step_s))
        hit = self._cache.get(key, _MISS)
        if hit is _MISS:
            hit = compute()
            if len(self._cache) > _CACHE_MAX:  # a backstop: forget_before keeps it small
                self._cache.clear()
            self._cache[key] = hit
        return hit  # type: ignore[return-value]

    def bin_for(self, pg: ProjectedGrasp) -> str:
        """The target bin: the candidate's own, else its material's."""
        cand = pg.candidate
        return cand.target_bin or self.config.material_bins.get(cand.material, '')

    # -- stage 1 ------------------------------------------------------------------------------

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
        return self.cached('pre', pg, lambda: self._pre_grasp(pg))

    def _pre_pose(self, pg: ProjectedGrasp) -> FloatArray:
        return lifted(pg.conveyor_T_grasp, self.entry.dx_m, self.entry.dz_m)

    def workspace_failure(self, pg: ProjectedGrasp) -> PlanFailure | None:
        """The grasp's first failure before any IK: non-finite, or the pre-grasp or grasp
        outside the workspace (cached per projected pose)."""
        if id(pg) in self._vouched[0]:
            return None
        return self.cached('outside', pg, lambda: self._outside(pg))

    def vouch_inside(self, pgs: Sequence[ProjectedGrasp]) -> None:
        """Take the workspace test of :meth:`workspace_failure` as passed for ``pgs`` (a
        vectorised screen found them surely inside) until the next call."""
        # by identity: the pair holds the projections, so no id is reused while it is in use
        # (a later decision's call replaces it; the scalar test answers the rest)
        self._vouched = (frozenset(map(id, pgs)), tuple(pgs))

    def _outside(self, pg: ProjectedGrasp) -> PlanFailure | None:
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

    def retreat_end_ik(self, pg: ProjectedGrasp) -> IKResult:
        """Every IK solution of the retreat's end pose (cached per projected pose)."""
        _, dx, dz = self.retreat_path
        return self.cached('retreat_end', pg, lambda: self.robot.ik(
            lifted(pg.conveyor_T_grasp, dx[-1], dz[-1])))

    def take_over_ik(self, pg: ProjectedGrasp) -> IKResult:
        """Every IK solution of the lift's pose where the transfer takes over
        (:attr:`take_over_index`; the retreat's end without blending), cached per projected
        pose: the transfer starts at one of them, so the pre-place bound counts from them."""
        k = self.take_over_index
        _, dx, dz = self.retreat_path
        if k == len(dx) - 1:
            return self.retreat_end_ik(pg)
        return self.cached('take_over', pg, lambda: self.robot.ik(
            lifted(pg.conveyor_T_grasp, dx[k], dz[k])))

    def _pre_grasp(self, pg: ProjectedGrasp) -> FloatArray | PlanFailure:
        outside = self.workspace_failure(pg)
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
        return self.cached('reach', pg, lambda: self._reach(pg))

    def _reach(self, pg: ProjectedGrasp) -> Reach | PlanFailure:
        q_pre = self.pre_grasp(pg)
        if isinstance(q_pre, PlanFailure):
            return q_pre
        grasp_ik = self.robot.nearest_ik(pg.conveyor_T_grasp, q_pre)
        if not grasp_ik.reachable:
            return _fail(Stage.WORKSPACE, 'no IK for the grasp: '
                         f'{grasp_ik.reason.value if grasp_ik.reason else ""}', pg)
        q_grasp = grasp_ik.solutions[0]
        # The retreat's path passes these poses: it would fail there, after the costly
        # tracking and retreat paths; say so now.
        for label, ik in (('retreat end', self.retreat_end_ik(pg)),
                          ('take-over of the lift', self.take_over_ik(pg))):
            if not ik.reachable:
                why = ik.reason.value if ik.reason else 'unreachable'
                return _fail(Stage.RETREAT, f'no IK for the {label}: {why} '
                             f'{ik.detail}'.rstrip(), pg)
        return Reach(q_pre, q_grasp)

    def reach_collision(self, pg: ProjectedGrasp, reach: Reach) -> PlanFailure | None:
        """(1) The grasp (gripper allowed on the belt) and pre-grasp configurations are free."""
        if not self.collision.is_free(reach.q_grasp, GRASP_CONTACT):
            return _fail(Stage.WORKSPACE, 'grasp configuration in collision', pg)
        if not self.collision.is_free(reach.q_pre):
            return _fail(Stage.WORKSPACE, 'pre-grasp configuration in collision', pg)
        return None

    # -- stage 2 ------------------------------------------------------------------------------

    def _tracking_poses(self, pg: ProjectedGrasp,
                        count: int | None = None) -> tuple[FloatArray, list[FloatArray]]:
        t_s, dx, dz = self.tracking_path
        grasp = pg.conveyor_T_grasp
        return t_s[:count].copy(), [lifted(grasp, x, z) for x, z in zip(dx[:count], dz[:count])]

    def tracking(self, pg: ProjectedGrasp, reach: Reach,
                 check_collision: bool = True) -> JointSamples | PlanFailure:
        """(2) Descent from the pre-grasp onto the moving object, then tracking at belt speed
        while the gripper closes: the Cartesian path along the object through nearest IK."""
        t_s, poses = self._tracking_poses(pg)
        return self._cartesian(Stage.TRACKING, t_s, poses, reach.q_pre, pg, check_collision)

    def tracking_start(self, pg: ProjectedGrasp, reach: Reach) -> JointSamples | PlanFailure:
        """The tracking's first state (position, velocity, acceleration; one sample) from its
        first four samples only: second-order differences at the first sample use no others,
        so it equals the full path's (to round-off). Lets the approach and the exact
        synchronisation test run before the whole Cartesian path is solved (most drafts that
        fail, fail there)."""
        t_s, poses = self._tracking_poses(pg, 4)
        # the first pose is the pre-grasp's, whose nearest IK from q_pre is q_pre
        qs = tj.ik_path(self.robot, poses, reach.q_pre, tj.MAX_IK_STEP_RAD, first_known=True)
        if isinstance(qs, str):
            return _fail(Stage.TRACKING, qs, pg)
        # the finite differences of differentiate() at the first sample, written out (two
        # small products instead of two np.gradient calls, in every draft)
        w1, w2 = self.head_weights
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

    def approach_duration_s(self, start_q: FloatArray, first: JointSamples) -> float | str:
        """(2) The duration of :meth:`approach` (same Ruckig input, so the same value) without
        sampling it, or why Ruckig cannot make it: what the synchronisation test needs."""
        return tj.ruckig_duration_s(start_q, first.q[0], self.robot.limits, first.qd[0],
                                    first.qdd[0])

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

    @property
    def take_over_index(self) -> int:
        """The lift's sample where the transfer takes over: the first at or after
        ``retreat_blend_s`` before its end (never before its second sample); its last sample
        without blending."""
        t_s = self.retreat_path[0]
        if self.retreat_blend_s <= 0.0:
            return len(t_s) - 1
        return max(1, int(np.searchsorted(t_s, t_s[-1] - self.retreat_blend_s - 1e-9)))

    def blended(self, lift: JointSamples) -> JointSamples:
        """The lift up to where the transfer takes over (:attr:`take_over_index`; all of it
        without blending): a prefix of the checked lift, ending in motion."""
        k = self.take_over_index
        return JointSamples(lift.t_s[:k + 1], lift.q[:k + 1], lift.qd[:k + 1], lift.qdd[:k + 1])

    @property
    def retreat_blend_s(self) -> float:
        """How long before the lift's end the transfer takes over (0: no blending)."""
        return self.config.retreat_blend_fraction * self.config.retreat_duration_s

    @property
    def retreat_floor_s(self) -> float:
        """The least time the lift takes in a plan (up to its take-over, or all of it)."""
        return float(self.retreat_path[0][self.take_over_index])

    def retreat(self, pg: ProjectedGrasp, q_from: FloatArray,
                check_collision: bool = True) -> JointSamples | PlanFailure:
        """(3) Lift from the belt, collision-checked on its samples."""
        t_s, dx, dz = self.retreat_path
        grasp = pg.conveyor_T_grasp
        return self._cartesian(Stage.RETREAT, t_s.copy(),
                               [lifted(grasp, x, z) for x, z in zip(dx, dz)], q_from, pg,
                               check_collision, rest_at_end=True)

    def _cartesian(self, stage: Stage, t_s: FloatArray, poses: list[FloatArray],
                   q_ref: FloatArray, pg: ProjectedGrasp | None,
                   check_collision: bool = True, rest_at_start: bool = False,
                   rest_at_end: bool = False) -> JointSamples | PlanFailure:
        qs = tj.ik_path(self.robot, poses, q_ref)
        if isinstance(qs, str):
            return _fail(stage, qs, pg)
        samples = tj.differentiate(t_s, qs, rest_at_start, rest_at_end)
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
        it (the descent's time left from there before the projected pick time); a failure if
        it is late."""
        t_arrive = pg.t_s - self.entry.lead_s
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
        drop = lifted(above, 0.0, -c.place_drop_height_m)
        if c.place_drop_height_m <= 0.0 or not self.robot.workspace(drop).inside:
            # the robot cannot go lower here (a delta at its floor): release from above
            return PlaceMotion(q_above, self._rest_at(q_above, self.release_s), 0.0, None,
                               in_passing=bin_name in self._openings)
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

    def _rest_at(self, q: FloatArray, duration_s: float) -> JointSamples:
        """The arm held still at ``q`` for ``duration_s`` (one sample when 0)."""
        t_s = tj.phase_times((duration_s,), self.config.cartesian_dt_s)
        still = np.repeat(np.asarray(q, dtype=float)[None, :], len(t_s), axis=0)
        return JointSamples(t_s, still, np.zeros_like(still), np.zeros_like(still))

    def release_in_passing(self, bin_name: str, transfer: JointSamples, place: PlaceMotion,
                           dwell_only: bool = False) -> tuple[float | None, PlaceMotion]:
        """When the release is commanded along ``transfer`` (None: at its end, as ``place``
        has it), and the place motion after the transfer: the dwell the gripper still needs
        at rest, if any. With ``dwell_only``, the command time is exact only where that
        dwell is not none (the search stops at a command early enough to leave none)."""
        if not place.in_passing:
            return None, place
        c_s = release_command_s(self.robot, transfer, self._openings[bin_name],
                                self.robot.gripper.letting_go_s,
                                self.config.release_timing_tolerance_s,
                                transfer.duration_s - self.release_s if dwell_only else -math.inf)
        dwell_s = max(0.0, c_s + self.release_s - transfer.duration_s)
        if dwell_s >= self.release_s - 1e-9:
            return None, place
        return c_s, PlaceMotion(place.q_above, self._rest_at(place.q_above, dwell_s), 0.0,
                                None)

    def _place_descent(self, above: FloatArray, q_above: FloatArray,
                       descent_s: float) -> tuple[JointSamples | PlanFailure, float]:
        """The descent into the bin and the release dwell; slowed down (once) as much as the
        limits need: the bin's motions are computed once, so they may as well be feasible."""
        c = self.config
        for attempt in range(2):
            t_s = tj.phase_times((descent_s, self.release_s), c.cartesian_dt_s)
            u = np.clip(t_s / descent_s, 0.0, 1.0)
            poses = [lifted(above, 0.0, -c.place_drop_height_m * float(s))
                     for s in tj.smoothstep5(u)]
            qs = tj.ik_path(self.robot, poses, q_above)
            if isinstance(qs, str):
                return _fail(Stage.PLACE_APPROACH, qs), descent_s
            scale = tj.time_scale_needed(tj.differentiate(t_s, qs, True, True),
                                         self.robot.limits)
            if scale <= 1.0 or attempt == 1:
                break
            descent_s *= scale * 1.05
        # from rest above the bin, down, and the release dwell at rest
        return self._cartesian(Stage.PLACE_APPROACH, t_s, poses, q_above, None,
                               rest_at_start=True, rest_at_end=True), descent_s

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

    def pre_place_bound_s(self, pg: ProjectedGrasp, place: PlaceMotion,
                          poses: int = 1) -> float:
        """(7) A lower bound of the pre-place motion from where it takes over from the lift to
        rest above the bin, least over the states the lift can be in there, from the IK of
        ``poses`` (1, 3 or 5) of the lift's poses around the take-over, not its path
        (:func:`~raapwaste_scheduler.take_over.lift_states`): the more poses, the tighter and
        the costlier.

        Without blending, rest to rest from the lift's end (Ruckig's per-joint minimum,
        jerk-limited, in closed form). With it (:func:`~raapwaste_scheduler.take_over.
        transfer_bound_s`), each joint at any velocity (1 pose), from its velocity (3), or
        Ruckig's duration from the whole state (5: the draft's own transfer, when the lift
        is in that state). Cached per projected pose and count."""
        if self.retreat_blend_s <= 0.0:
            return self.cached('pre_place_bound', pg, lambda: self._rest_to_rest_bound_s(
                self.retreat_end_ik(pg).solutions, place.q_above))
        return self.cached(f'pre_place_bound_{poses}', pg, lambda: take_over.transfer_bound_s(
            self.take_over_states(pg, poses), place.q_above, self.robot.limits,
            self._multi_turn))

    def _rest_to_rest_bound_s(self, qs: Sequence[FloatArray], q_above: FloatArray) -> float:
        if not qs:
            return 0.0
        d = np.array(qs) - q_above
        # a multi-turn joint may end a turn away from this solution: the wrapped distance
        d = np.where(self._multi_turn, bounds.wrapped(d), d)
        return float(np.min(np.max(tj.min_rest_to_rest_joint_s(d, self.robot.limits),
                                   axis=1)))

    def take_over_states(self, pg: ProjectedGrasp, poses: int = 1
                         ) -> tuple[take_over.LiftState, ...]:
        """Every state the lift can be in where the transfer takes over, from the IK of
        ``poses`` of its poses (:func:`~raapwaste_scheduler.take_over.lift_states`); cached
        per projected pose and count."""
        return self.cached(f'take_over_{poses}', pg, lambda: take_over.lift_states(
            self._lift_solutions(pg), self.take_over_index, self.retreat_path[0],
            self._multi_turn, (poses - 1) // 2))

    def _lift_solutions(self, pg: ProjectedGrasp) -> Callable[[int], tuple[FloatArray, ...]]:
        """Every IK solution of the lift's pose at a sample, cached per projected pose and
        sample (the take-over's and the end's are the stages' own): the 5-pose states reuse
        the 3-pose states' poses."""
        _, dx, dz = self.retreat_path
        known = {self.take_over_index: self.take_over_ik, len(dx) - 1: self.retreat_end_ik}

        def solutions(i: int) -> tuple[FloatArray, ...]:
            solve = known.get(i)
            if solve is not None:
                return solve(pg).solutions
            return self.cached(f'lift_ik_{i}', pg, lambda: self.robot.ik(
                lifted(pg.conveyor_T_grasp, dx[i], dz[i]))).solutions
        return solutions

    # -- the whole pipeline -------------------------------------------------------------------

    def reach_in_time(self, pg: ProjectedGrasp, start: StartState
                      ) -> tuple[Reach, PlaceMotion] | PlanFailure:
        """The cheap tests, cheapest first: the bin's place motions (5, 6), the pre-grasp (1),
        a bound of the approach from rest at the start against the object's arrival (4: the
        cheapest rejection of the projections the robot cannot reach in time), and the rest
        of stage 1. The stage results, or the first failure."""
        place = self.place(self.bin_for(pg))
        if isinstance(place, PlanFailure):
            return _fail(place.stage, place.reason, pg)
        q_pre = self.pre_grasp(pg)
        if isinstance(q_pre, PlanFailure):
            return q_pre
        approach_s = tj.from_rest_jerk_bound_s(start.q, q_pre, self.robot.limits)
        sync = self.synchronise(pg, start, approach_s)
        if isinstance(sync, PlanFailure):
            return sync
        reach = self.reach(pg)
        if isinstance(reach, PlanFailure):
            return reach
        return reach, place

    def draft(self, pg: ProjectedGrasp, start: StartState,
              screened: bool = False) -> Draft | PlanFailure:
        """Stages 1-6 and the direct pre-place motion with every limit checked, but the
        motions not yet collision-checked (the costliest part, left to :meth:`verify` for the
        candidates that can still win). The draft's duration bounds the plan's from below.

        Args:
            screened: The caller has seen :meth:`reach_in_time` pass for ``pg`` and ``start``
                (it is not run again; its stage results are cached).
        """
        if screened:
            reach: Reach | PlanFailure = self.reach(pg)
            place = self.place(self.bin_for(pg))
        else:
            cheap = self.reach_in_time(pg, start)
            if isinstance(cheap, PlanFailure):
                return cheap
            reach, place = cheap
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
        approach_s = self.approach_duration_s(start.q, head)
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
        pre, full_lift = None, None
        if self.retreat_blend_s > 0.0:  # the transfer takes over from the moving lift
            cut = self.blended(lift)
            moving = tj.ruckig_motion(cut.q[-1], place.q_above, self.robot.limits,
                                      self.config.cartesian_dt_s, qd0=cut.qd[-1],
                                      qdd0=cut.qdd[-1])
            if isinstance(moving, JointSamples):
                lift, pre, full_lift = cut, moving, lift
        if pre is None:
            direct = self.direct_pre_place(lift.q[-1], place.q_above)
            pre = direct if isinstance(direct, JointSamples) else None
        head_s = pg.t_s - self.entry.lead_s - start.t_s + track.duration_s
        # without the direct motion, the pre-place bound the planner's path cannot beat
        tail_s = pre.duration_s if pre is not None else self.pre_place_bound_s(pg, place)
        duration = head_s + lift.duration_s + tail_s + place.floor_s
        release = None
        if pre is not None and place.in_passing and full_lift is not None:
            # The gripper's dwell after this transfer counts when the verification keeps it;
            # if the transfer collides, the whole lift and a rest-to-rest motion replace it,
            # with a dwell of their own (at least none).
            fallback_s = head_s + full_lift.duration_s + self._rest_to_rest_bound_s(
                [full_lift.q[-1]], place.q_above)
            if fallback_s > duration:
                release = self.release_in_passing(self.bin_for(pg), pre, place, dwell_only=True)
                duration = min(duration + release[1].duration_s, fallback_s)
                if release[0] is not None and release[1].duration_s <= 0.0:
                    release = None  # no dwell: the verification finds the earliest command
        return Draft(pg, start, reach, delay, approach, track, lift, pre, place, duration,
                     full_lift, release)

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
        lift = draft.retreat
        if draft.pre_place is not None and \
                self._check_collision(Stage.PRE_PLACE, draft.pre_place, pg) is None:
            pre = draft.pre_place
        elif draft.full_retreat is not None:
            # a blended transfer that collides: the whole lift to rest, then rest to rest
            lift = draft.full_retreat
            bad = self._check_collision(Stage.RETREAT, lift, pg)
            if bad is not None:
                return bad
            pre = self.pre_place(lift.q[-1], draft.place.q_above, pg)
        else:
            pre = self.planned_pre_place(draft.retreat.q[-1], draft.place.q_above, pg)
        if isinstance(pre, PlanFailure):
            return pre
        bin_name = self.bin_for(pg)
        release_at_s, place = draft.release if draft.release is not None and \
            pre is draft.pre_place else self.release_in_passing(bin_name, pre, draft.place)
        return assemble_plan(self.robot, self.entry, bin_name, pg, draft.start,
                             draft.delay_s, rule, (draft.approach, draft.tracking, lift, pre),
                             place, release_at_s)

    def plan(self, pg: ProjectedGrasp, start: StartState, rule: str = '') -> \
            ManipulationPlan | PlanFailure:
        """Every stage for one projected grasp; the plan or the first failure."""
        draft = self.draft(pg, start)
        return draft if isinstance(draft, PlanFailure) else self.verify(draft, rule)
