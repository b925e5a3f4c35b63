"""The scheduler: queue in, one plan (or a reason) out, with statistics per decision.

``decide(start_q, t_start_s)`` prunes the queue, projects every candidate k times, lets the
active rule search the pick and place pipeline, claims the chosen object and returns its plan.
Planning the next object while one executes: call ``decide(plan.end_positions, plan.end_time_s)``.
A plan the caller drops without sorting its object: ``release([object_id])`` queues the
object again.

Parallel evaluation: ``parallel`` = 'serial' (default) or 'threads' (a ThreadPoolExecutor,
batches of ``workers`` candidates, one collision world per thread). Measured on this 2-core
machine (``bench/bench_scheduler.py``, 60 full pipelines on the UR5e): serial 197 ms, threads
189 ms (the pipeline is Python holding the GIL), a process pool of 2 workers 104 ms. Processes
only pay off for batches of many full evaluations, which the lazy rules avoid; a decision
typically runs ~10-20 pipelines, so serial stays the default and no process mode is wired in.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from raapwaste_robots.model import CellDescription, RobotModel
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.errors import SchedulerConfigError, UnknownRuleError
from raapwaste_scheduler.evaluation import Evaluator, Mapper, ObjectCandidates, serial_map
from raapwaste_scheduler.motions import CollisionChecker, PerThreadChecker, StartState
from raapwaste_scheduler.pipeline import PickPlacePipeline
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.queue import GraspQueue, PushResult
from raapwaste_scheduler.records import (
    FloatArray,
    GraspCandidate,
    ManipulationPlan,
    NoPlan,
    NoPlanKind,
    Stage,
    top_down_pose,
)
from raapwaste_scheduler.rules import Rule, get_rule
from raapwaste_scheduler.screens import PlanBounds

CACHE_KEEP_S = 10.0
"""How long before a decision's start the pipeline keeps its per-projection results, s."""


@dataclass(frozen=True)
class DecisionStats:
    """What one decision did."""

    rule: str
    queue_size: int
    pruned: int
    projections: int
    bounds_evaluated: int
    candidates_evaluated: int
    plans_verified: int = 0
    """Drafts the best-first search collision-checked (the costliest stage)."""
    failures_by_stage: dict[Stage, int] = field(default_factory=dict)
    latency_s: float = 0.0
    stage_time_s: dict[str, float] = field(default_factory=dict)
    chosen_object: int | None = None


def start_of_request(joint_names: Sequence[str], names: Sequence[str],
                     positions: Sequence[float], start_time_s: float,
                     now_s: float) -> tuple[FloatArray, float] | str:
    """A plan request's start: the joint positions in the robot's order and the start time,
    or why the request is bad. The one reading of a request, for the node and headless alike.

    The state may list the joints in any order (and more joints); a start time <= 0 means now.
    Finite values and the joint limits are the decision's own checks.
    """
    if len(names) != len(positions):
        return f'start_state has {len(names)} names but {len(positions)} positions'
    by_name = dict(zip(names, positions))
    missing = [n for n in joint_names if n not in by_name]
    if missing:
        return f'start_state lacks joints {missing} (robot joints {list(joint_names)})'
    q = np.array([float(by_name[n]) for n in joint_names])
    return q, (start_time_s if start_time_s > 0.0 else now_s)


def downstream_limit_x_m(robot: RobotModel, z_m: float = 0.05) -> float:
    """The largest belt x the tool can reach pointing down near the belt (scan of the
    workspace along the belt, across its centre region); +inf when nothing is reachable."""
    x0 = float(robot.conveyor_T_base[0, 3])
    best = -math.inf
    for y in (-0.2, -0.1, 0.0, 0.1, 0.2):
        for x in np.arange(x0 + 3.0, x0 - 3.0, -0.01):
            if robot.workspace(top_down_pose(float(x), y, z_m, 0.0)).inside:
                best = max(best, float(x))
                break
    return best if math.isfinite(best) else math.inf


class Scheduler:
    """Queue Q, projection, pipelines and the active rule, over one robot and its cell."""

    def __init__(self, robot: RobotModel, collision: CollisionChecker,
                 config: SchedulerConfig | None = None, queue: GraspQueue | None = None,
                 collision_factory: Callable[[], CollisionChecker] | None = None,
                 cell: CellDescription | None = None) -> None:
        """Args:
            robot: The robot model (pure, shared).
            collision: Its collision world, used by the serial evaluation.
            config: Parameters (defaults when None).
            queue: The queue to read (a new one when None).
            collision_factory: Makes one collision world per worker thread when
                ``parallel`` is 'threads' (fcl worlds are not thread-safe); without it
                ``collision`` is shared and must be.
            cell: The cell, whose bins' openings a release in passing aims at (without it,
                every release is at rest above the bin).
        """
        self.config = config or SchedulerConfig()
        if self.config.parallel == 'threads' and collision_factory is not None:
            collision = PerThreadChecker(collision_factory)
        self.pipeline = PickPlacePipeline(robot, collision, self.config, cell)
        self.bounds = PlanBounds(self.pipeline)
        for bin_name in robot.place_configurations:  # once per bin, now rather than mid-decision
            self.pipeline.place(bin_name)
        # OMPL, the pre-place motion's fallback, loads now too: at its first use mid-decision
        # the import took 1.2 s of that decision, and the node's memory stepped up by 8 MB
        # half an hour into a trial (issue 18's soak read it as growth)
        import raapwaste_scheduler.planning  # noqa: F401
        self.queue = queue or GraspQueue()
        self.rule: Rule = self._rule(self.config.rule)
        self.downstream_x_m = downstream_limit_x_m(robot) + self.config.downstream_margin_m
        self.last_stats: DecisionStats | None = None
        self.released = 0
        """Claims released so far (objects queued again after their plan was dropped)."""
        self._pool: ThreadPoolExecutor | None = None

    @staticmethod
    def _rule(name: str) -> Rule:
        try:
            return get_rule(name)
        except UnknownRuleError as exc:
            raise SchedulerConfigError(f'parameter \'rule\': {exc.args[0]}') from exc

    @property
    def robot(self) -> RobotModel:
        return self.pipeline.robot

    def set_rule(self, name: str) -> None:
        """Switch the rule (at run time); raises SchedulerConfigError for an unknown name."""
        self.rule = self._rule(name)

    def push(self, candidate: GraspCandidate) -> PushResult:
        """Queue (or update) a grasp candidate."""
        return self.queue.push(candidate)

    def close(self) -> None:
        """Stop the worker threads, if any."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def _mapper(self) -> tuple[Mapper, int]:
        if self.config.parallel == 'threads':
            if self._pool is None:
                self._pool = ThreadPoolExecutor(self.config.workers,
                                                thread_name_prefix='scheduler')
            pool = self._pool
            return (lambda fn, items: list(pool.map(fn, items))), self.config.workers
        return serial_map, 1

    def _bad_start(self, start_q: FloatArray, t_start_s: float) -> str | None:
        q = np.asarray(start_q, dtype=float)
        if q.shape != (len(self.robot.joint_names),) or not np.all(np.isfinite(q)):
            return f'start state must be {len(self.robot.joint_names)} finite joint values'
        if not math.isfinite(t_start_s):
            return 'start time is not finite'
        if not self.robot.limits.within(q):
            return 'start state outside the joint limits'
        return None

    def release(self, object_ids: Iterable[int]) -> int:
        """Queue the objects of plans dropped unsorted again, as when claimed
        (:meth:`GraspQueue.release`); how many were claimed."""
        released = sum(self.queue.release(object_id) for object_id in object_ids)
        self.released += released
        return released

    def decide(self, start_q: Sequence[float] | FloatArray, t_start_s: float,
               claim: bool = True, exclude: Collection[int] = (),
               pick_before: Mapping[int, float] | None = None) -> ManipulationPlan | NoPlan:
        """The active rule's plan for the robot at rest at ``start_q`` from ``t_start_s``.

        Never raises on bad input: an unusable start state, an empty queue or no feasible
        candidate is a NoPlan with the kind, the reason and the failures by stage.

        Args:
            claim: Take the chosen object out of the queue (later updates of it ignored).
            exclude: Object ids not to plan for (they stay queued).
            pick_before: Object id → a time (s): plan for that object only with a grasp
                strictly before it (another robot of a line would grasp it then).
        """
        t0 = time.perf_counter()
        c = self.config
        rule = self.rule  # read once: set_rule may switch it from another thread meanwhile
        q0 = np.asarray(start_q, dtype=float)
        bad = self._bad_start(q0, t_start_s)
        if bad is not None:
            self._stats(rule, 0, 0, None, t0)
            return NoPlan(bad, kind=NoPlanKind.BAD_REQUEST)
        pruned = self.queue.prune(t_start_s, c.max_age_s, c.belt_speed_mps, self.downstream_x_m)
        # A fresh request may start up to a plan's length before a pipelined one: keep that.
        self.pipeline.forget_before(t_start_s - CACHE_KEEP_S)
        queued = [(rank, cand) for rank, cand in self.queue.snapshot()
                  if cand.object_id not in exclude]
        if not queued:
            self._stats(rule, len(pruned), 0, None, t0)
            why = [f'{len(pruned)} stale pruned'] if pruned else []
            if exclude:
                why.append(f'{len(exclude)} excluded')
            return NoPlan('queue empty' + (f' ({", ".join(why)})' if why else ''),
                          kind=NoPlanKind.QUEUE_EMPTY)
        times = projection_times(t_start_s + c.min_lead_s, c.projection_count,
                                 c.projection_step_s)
        # A deadline keeps a prefix of the time-ordered projections; none left, no object.
        before = pick_before or {}
        objects = [ObjectCandidates(rank, cand, tuple(projections))
                   for rank, cand in queued
                   if (projections := [pg for pg in project(cand, times, c.belt_speed_mps, rank)
                                       if pg.t_s < before.get(cand.object_id, math.inf)])]
        mapper, batch = self._mapper()
        ev = Evaluator(self.bounds, StartState(q0, t_start_s), objects, rule.name, mapper,
                       batch)
        plan = rule.choose(ev)
        self._stats(rule, len(pruned), len(queued), ev, t0,
                    None if plan is None else plan.object_id)
        if plan is None:
            return NoPlan(f'no feasible plan for {len(queued)} objects x '
                          f'{len(times)} projections', dict(ev.failures),
                          tuple(ev.first_failures.values()))
        if claim:
            self.queue.claim(plan.object_id)
        return dataclasses.replace(plan, candidates_evaluated=ev.candidates_evaluated)

    def _stats(self, rule: Rule, pruned: int, queued: int, ev: Evaluator | None, t0: float,
               chosen: int | None = None) -> None:
        self.last_stats = DecisionStats(
            rule=rule.name, queue_size=queued, pruned=pruned,
            projections=0 if ev is None else sum(len(o.projections) for o in ev.objects),
            bounds_evaluated=0 if ev is None else ev.bounds_evaluated,
            candidates_evaluated=0 if ev is None else ev.candidates_evaluated,
            plans_verified=0 if ev is None else ev.plans_verified,
            failures_by_stage={} if ev is None else dict(ev.failures),
            latency_s=time.perf_counter() - t0,
            stage_time_s={} if ev is None else dict(ev.stage_time_s), chosen_object=chosen)
