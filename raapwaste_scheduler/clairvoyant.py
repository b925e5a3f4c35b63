"""The clairvoyant bound: the most pieces a robot could sort from a trial's whole stream of
grasps, knowing every arrival in advance. No scheduling rule can sort more, so a rule's ST
over the bound's is its efficiency.

The model (what is relaxed is said at each step; nothing is ever narrower or slower than the
scheduler, the tree and the executor are):

1. **A pick option** ``(piece, t)``: the piece picked at a projection time ``t`` (the
   projections lie on the global grid of ``projection_step_s``), by one plan ending at rest at
   the end state of its bin's place motion. ``t`` runs from the first projection a decision
   after the piece's detection can hold (``t_detect + min_lead_s``) to the last one any decision
   could hold before the queue prunes the piece (past ``max_age_s`` or the workspace's
   downstream end, plus ``min_lead_s`` and ``k`` steps). At each ``t`` the pipeline's own tests
   that do not depend on the start run (so they reject exactly what they would reject in a
   decision): stage 1 (workspace, the IK of the pre-grasp, the grasp and the retreat's end) and
   the tracking's first state within limits. *Relaxed:* collisions, the Cartesian tracking and
   retreat paths and the pre-place path are not checked, so a window is at least as wide as
   the real one.
2. **Its start**: a plan starts at rest at a *rest state*, home or a bin's end state. From rest
   state ``r`` the pick at ``t`` needs a start ``S <= t - min_lead_s`` and ``S <= t - L -
   A``, ``L`` the descent's time left at the pre-grasp (all of ``descent_duration_s`` without
   blending) and ``A`` the pipeline's approach duration from rest at ``r`` to the
   tracking's first state (:meth:`~raapwaste_scheduler.pipeline.PickPlacePipeline.
   approach_duration_s`, the value its synchronisation test compares). *Relaxed:* by
   ``start_tolerance_s`` (a measured rest state differs from the commanded one by the tracking
   error).
3. **Its end**: the plan ends no sooner than ``t`` plus :meth:`~raapwaste_scheduler.screens.
   PlanBounds.placement_bound_s` from five of the lift's poses (the hold and retreat, the bin's
   place motions, and the pre-place motion bounded as the refined bound of the best-first
   search bounds it: the least, over the lift's IK branches where the transfer takes over, of
   Ruckig's transfer from the lift's whole state there, or without blending the per-joint
   rest-to-rest minimum from the retreat's end). The piece counts when its release (that end,
   less the place motions after the release) is no later than the trial's end. *Relaxed:* the
   pre-place motion's real path, and without blending its synchronisation of the joints.
4. **Between plans**: the next plan starts no sooner than ``pause_s`` after the previous one's
   end (the tree's: ``handover_margin_s`` for a pipelined plan, ``plan_lead_s`` after now for
   a fresh one; the caller passes the smaller). The robot may first go home (the tree waits
   there when it has no plan, and returns there after a failure): no sooner than the per-joint
   time-optimal rest-to-rest motion allows. The first plan starts at home, ``pause_s`` after
   ``start_s``.
5. *Relaxed altogether:* planning time, the horizon of ``k`` projections, the queue's view (a
   piece is known from its detection), misses and other failures (a failed attempt sorts
   nothing and ends at home, which the model reaches no later).

Assumed, not relaxed: the pipeline's bounds are admissible (its exact search depends on it);
every plan starts at rest at home or at the end of a complete plan (pipelined plans start at
the running plan's end state; a fresh plan where the robot rests; after a failure the tree
goes home first).

The solver (:func:`max_sorted`) is exact: a longest path over the options in time order, where
the robot's state after a pick is its rest state and the time it is free, and an earlier free
time dominates. Each piece is sorted at most once: a path's label carries the pieces it picked
whose windows are still open (few: a window spans a cycle or two), and labels are kept while
no other has as many picks with a subset of those pieces. Events (the latest start of an
option from each rest state; the time a rest state is free after it) are swept in time order.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.horizon import place_end_q
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.projection import project, projection_times
from raapwaste_scheduler.records import FloatArray, GraspCandidate, PlanFailure
from raapwaste_scheduler.scheduler import Scheduler
from raapwaste_scheduler.screens import REFINED_POSES

HOME = 'home'
"""The name of the home rest state (index 0 of :func:`rest_states`)."""


@dataclass(frozen=True)
class PickOption:
    """One way to sort one piece: pick it at ``t_pick_s`` (see the module's model).

    Attributes:
        piece: The piece's (object) id.
        t_pick_s: The projection time of the pick.
        rest: The rest state the plan ends at (its bin's).
        free_s: No sooner than this the plan has ended (a lower bound).
        latest_start_s: Per rest state, the latest time the robot may rest there, free, and
            still make this pick (-inf: it cannot from there). Each is below ``t_pick_s``.
    """

    piece: int
    t_pick_s: float
    rest: int
    free_s: float
    latest_start_s: tuple[float, ...]


@dataclass(frozen=True)
class Solution:
    """The most pieces sorted, and one schedule that sorts them (in time order)."""

    count: int
    picks: tuple[PickOption, ...] = ()


@dataclass(eq=False)
class _Label:
    """A path's head: picks so far, its picked pieces whose windows are still open, and how it
    got here."""

    value: int
    recent: frozenset[int]
    option: PickOption | None = None
    parent: _Label | None = None


def _pareto(labels: list[_Label]) -> list[_Label]:
    """The labels no other dominates (as many picks or more, with a subset of the pieces)."""
    kept: list[_Label] = []
    for label in sorted(labels, key=lambda lab: (-lab.value, len(lab.recent))):
        if not any(k.value >= label.value and k.recent <= label.recent for k in kept):
            kept.append(label)
    return kept


def _pruned(labels: list[_Label], key_s: float, window_end: dict[int, float]) -> list[_Label]:
    """The labels without the pieces whose windows ended by ``key_s`` (no later option is of
    them), then only those not dominated."""
    out = []
    for label in labels:
        recent = frozenset(p for p in label.recent if window_end[p] > key_s)
        out.append(label if recent == label.recent else
                   _Label(label.value, recent, label.option, label.parent))
    return _pareto(out)


def _closure(transfer_s: Sequence[Sequence[float]]) -> list[list[float]]:
    """Shortest moves between rest states through others (Floyd-Warshall), 0 to itself."""
    n = len(transfer_s)
    d = [[0.0 if i == j else float(transfer_s[i][j]) for j in range(n)] for i in range(n)]
    for k in range(n):
        for i in range(n):
            for j in range(n):
                d[i][j] = min(d[i][j], d[i][k] + d[k][j])
    return d


def max_sorted(options: Sequence[PickOption], transfer_s: Sequence[Sequence[float]],
               pause_s: float = 0.0, start_rest: int = 0, start_s: float = 0.0) -> Solution:
    """The most options of distinct pieces one robot can carry out in a row (exact).

    Args:
        options: The pick options (any order).
        transfer_s: ``transfer_s[a][b]``: the least time to move from rest at rest state ``a``
            to rest at ``b`` without a plan (inf: never); the diagonal is ignored.
        pause_s: The least time between a plan's end and the next plan's start.
        start_rest: Where the robot rests at ``start_s``.

    Raises:
        ValueError: An option whose latest start is not before its pick, or whose end is not
            after it, or with the wrong number of rest states.
    """
    rests = len(transfer_s)
    moves = _closure(transfer_s)
    window_end: dict[int, float] = {}
    events: list[tuple[float, int, int, int]] = []  # (key s, 0 insert | 1 query, option, rest)
    for i, o in enumerate(options):
        if len(o.latest_start_s) != rests or not 0 <= o.rest < rests:
            raise ValueError(f'option {i}: {len(o.latest_start_s)} latest starts and rest '
                             f'{o.rest}, for {rests} rest states')
        if not max(o.latest_start_s) < o.t_pick_s <= o.free_s:
            raise ValueError(f'option {i}: needs latest start < pick <= end, got '
                             f'{max(o.latest_start_s)}, {o.t_pick_s}, {o.free_s}')
        window_end[o.piece] = max(window_end.get(o.piece, -math.inf), o.t_pick_s)
        events += [(latest, 1, i, r) for r, latest in enumerate(o.latest_start_s)
                   if latest > -math.inf]
        events += [(o.free_s + moves[o.rest][r] + pause_s, 0, i, r) for r in range(rests)
                   if moves[o.rest][r] < math.inf]
    events += [(start_s + moves[start_rest][r] + pause_s, 0, -1, r) for r in range(rests)
               if moves[start_rest][r] < math.inf]  # option -1: the start
    # inserts before queries at the same time (free then is in time); an option's queries
    # all come before its inserts (latest start < pick <= end)
    events.sort(key=lambda e: (e[0], e[1]))
    free: list[list[_Label]] = [[] for _ in range(rests)]  # per rest state: labels there
    start = _Label(0, frozenset())
    reached: list[list[_Label]] = [[] for _ in options]
    best = start
    for key_s, kind, i, r in events:
        if kind == 0:
            labels = [start] if i < 0 else _pruned(reached[i], key_s, window_end)
            if i >= 0:
                reached[i] = labels
            free[r] = _pruned(free[r] + labels, key_s, window_end)
            continue
        o = options[i]
        free[r] = _pruned(free[r], key_s, window_end)
        for label in free[r]:
            if o.piece not in label.recent:
                new = _Label(label.value + 1, label.recent | {o.piece}, o, label)
                reached[i].append(new)
                if new.value > best.value:
                    best = new
    picks = []
    head: _Label | None = best
    while head is not None and head.option is not None:
        picks.append(head.option)
        head = head.parent
    return Solution(best.value, tuple(reversed(picks)))


# -- the model of a trial's stream -----------------------------------------------------------

@dataclass(frozen=True)
class RestStates:
    """Where plans start: home (index 0) and each bin's end state, with the moves home."""

    names: tuple[str, ...]
    q: tuple[FloatArray, ...]
    transfer_s: tuple[tuple[float, ...], ...]


def rest_states(scheduler: Scheduler, bins: Sequence[str]) -> RestStates:
    """Home and the end state of each bin's place motion (the bins the pipeline can place
    in), with the least rest-to-rest time from each to home (each joint time-optimal alone;
    no move between bins without a plan)."""
    pipe = scheduler.pipeline
    names, qs = [HOME], [np.asarray(scheduler.robot.home, dtype=float)]
    for name in dict.fromkeys(bins):
        q_end = place_end_q(pipe, name)
        if q_end is not None:
            names.append(name)
            qs.append(q_end)
    limits = scheduler.robot.limits
    home_s = [float(np.max(tj.min_rest_to_rest_joint_s(qs[0] - q, limits))) for q in qs]
    transfer = tuple(tuple(home_s[a] if b == 0 else math.inf for b in range(len(qs)))
                     for a in range(len(qs)))
    return RestStates(tuple(names), tuple(qs), transfer)


def pick_options(scheduler: Scheduler, stream: Sequence[GraspCandidate], duration_s: float,
                 rests: RestStates, start_tolerance_s: float = 0.005) -> list[PickOption]:
    """Every pick option of the stream's pieces (the module's model, steps 1-3)."""
    pipe, c = scheduler.pipeline, scheduler.config
    step, v = c.projection_step_s, c.belt_speed_mps
    rest_of = {name: i for i, name in enumerate(rests.names)}
    out: list[PickOption] = []
    for cand in stream:
        if not cand.is_finite():
            continue
        # the last decision that still holds the piece (the queue prunes it after), and its
        # last projection
        last_s = cand.t_detect_s + c.max_age_s
        if v > 0.0 and math.isfinite(scheduler.downstream_x_m):
            last_s = min(last_s, cand.t_detect_s + (scheduler.downstream_x_m - cand.x_m) / v)
        first = projection_times(cand.t_detect_s + c.min_lead_s, 1, step)[0]
        count = int(math.floor((last_s + c.min_lead_s + c.projection_count * step - first)
                               / step + 1e-9)) + 1
        if count <= 0:
            continue
        pgs = project(cand, projection_times(first, count, step), v)
        if not pgs:
            continue
        bin_name = pipe.bin_for(pgs[0])
        place = pipe.place(bin_name)
        if isinstance(place, PlanFailure) or bin_name not in rest_of:
            continue
        screen = scheduler.bounds.workspace_screen(pgs)
        after_release_s = place.duration_s - place.release_t_s
        # a release in passing may come as soon as the transfer starts: the piece is let go
        # no earlier than the hold, the lift's least time and the gripper's opening after
        # the pick, whatever the plan's end
        let_go_s = pipe.hold_s + pipe.retreat_floor_s + pipe.release_s
        for j, pg in enumerate(pgs):
            if screen is not None and screen[j] < 0:
                continue  # surely outside the workspace
            reach = pipe.reach(pg)
            if isinstance(reach, PlanFailure):
                continue
            head = pipe.tracking_start(pg, reach)
            if isinstance(head, PlanFailure):
                continue
            end_s = scheduler.bounds.placement_bound_s(pg, StartState(rests.q[0], 0.0),
                                                        poses=REFINED_POSES)
            if end_s is None or (pg.t_s + let_go_s if place.in_passing
                                 else end_s - after_release_s) > duration_s:
                continue
            latest = []
            for q in rests.q:
                approach_s = pipe.approach_duration_s(q, head)
                latest.append(-math.inf if isinstance(approach_s, str) else
                              pg.t_s - max(c.min_lead_s, pipe.entry.lead_s + approach_s) +
                              start_tolerance_s)
            if max(latest) > -math.inf:
                out.append(PickOption(cand.object_id, pg.t_s, rest_of[bin_name], end_s,
                                      tuple(latest)))
    return out


@dataclass(frozen=True)
class ClairvoyantBound:
    """The bound of one stream, and what it took.

    Attributes:
        pieces: The most pieces the robot could sort (placed in their bins).
        duration_s: The trial's length.
        stream_pieces: Pieces in the stream.
        pickable_pieces: Pieces with at least one pick option.
        options: Pick options.
        build_s, solve_s: Wall time to build the options and to solve.
        picks: One schedule that sorts ``pieces``.
    """

    pieces: int
    duration_s: float
    stream_pieces: int
    pickable_pieces: int
    options: int
    build_s: float
    solve_s: float
    picks: tuple[PickOption, ...] = field(default=(), repr=False)

    @property
    def per_min(self) -> float:
        """The bound as a throughput: pieces per minute of the trial."""
        return self.pieces * 60.0 / self.duration_s if self.duration_s > 0 else 0.0

    def summary(self) -> dict[str, float | int]:
        """The figures a trial report carries."""
        return {'pieces': self.pieces, 'per_min': self.per_min,
                'stream_pieces': self.stream_pieces, 'pickable_pieces': self.pickable_pieces,
                'options': self.options, 'build_s': round(self.build_s, 3),
                'solve_s': round(self.solve_s, 3)}


def clairvoyant_bound(scheduler: Scheduler, stream: Sequence[GraspCandidate],
                      duration_s: float, pause_s: float = 0.0,
                      start_tolerance_s: float = 0.005) -> ClairvoyantBound:
    """The clairvoyant bound of ``stream`` (each piece's grasp as the scheduler gets it) for
    the robot, cell and parameters of ``scheduler``, over a trial of ``duration_s`` that starts
    with the robot at home at 0.

    Args:
        pause_s: The least time between a plan's end and the next one's start (see step 4).
        start_tolerance_s: How much earlier than the model's a start may be (step 2).
    """
    t0 = time.perf_counter()
    bins = [*scheduler.config.material_bins.values(),
            *(cand.target_bin for cand in stream if cand.target_bin)]
    rests = rest_states(scheduler, bins)
    options = pick_options(scheduler, stream, duration_s, rests, start_tolerance_s)
    t1 = time.perf_counter()
    solution = max_sorted(options, rests.transfer_s, pause_s)
    return ClairvoyantBound(solution.count, duration_s, len({c.object_id for c in stream}),
                            len({o.piece for o in options}), len(options), t1 - t0,
                            time.perf_counter() - t1, solution.picks)
