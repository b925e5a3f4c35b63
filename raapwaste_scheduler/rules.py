"""Scheduling rules: small strategies over the same pipeline.

A rule gets an :class:`~raapwaste_scheduler.evaluation.Evaluator` for one decision and returns
the plan it prefers (or None). Adding a rule is one class here and one line in ``RULES``;
nothing else changes.

The paper's rules: FIFO (Algorithm 2: first feasible in arrival order, early exit), SPT
(Algorithm 3: shortest total plan over all candidates). The variants it names: LIFO, SSPT
(second shortest), LPT (longest), SD / LD (shortest / longest distance from the tool).
Durations are per object: an object's duration is that of its shortest plan.

Two rules look past the next pick (docs/SCHEDULING.md): ``slack`` (earliest deadline first
when SPT's object stays reachable) and ``lookahead`` (a rolling horizon of
``lookahead_horizon`` picks, beam search).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from raapwaste_scheduler import horizon
from raapwaste_scheduler.errors import UnknownRuleError
from raapwaste_scheduler.evaluation import Evaluator, ObjectCandidates
from raapwaste_scheduler.motions import StartState
from raapwaste_scheduler.records import ManipulationPlan


class Rule(Protocol):
    """A scheduling rule."""

    @property
    def name(self) -> str: ...

    def choose(self, ev: Evaluator) -> ManipulationPlan | None:
        """The plan this rule prefers among the decision's candidates, or None."""
        ...


@dataclass(frozen=True)
class FirstFeasible:
    """The first object with a feasible plan in an order given by ``key`` (early exit)."""

    name: str
    key: Callable[[Evaluator, ObjectCandidates], float]
    description: str = ''

    def choose(self, ev: Evaluator) -> ManipulationPlan | None:
        return ev.first_feasible(sorted(ev.objects, key=lambda obj: self.key(ev, obj)))


@dataclass(frozen=True)
class RankedByDuration:
    """The ``rank``-th shortest object (0 = SPT, 1 = SSPT); falls back to the best found."""

    name: str
    rank: int
    description: str = ''

    def choose(self, ev: Evaluator) -> ManipulationPlan | None:
        plans = list(itertools.islice(ev.by_duration(), self.rank + 1))
        return plans[-1] if plans else None


@dataclass(frozen=True)
class Longest:
    """LPT: the object whose shortest plan is the longest (every object evaluated)."""

    name: str = 'lpt'
    description: str = 'longest processing time'

    def choose(self, ev: Evaluator) -> ManipulationPlan | None:
        return max(ev.by_duration(), key=lambda plan: plan.duration_s, default=None)


_SLACK_TRIES = 2
"""Urgent objects slack plans exactly, earliest deadline first, before it keeps SPT's plan."""


@dataclass(frozen=True)
class LeastSlack:
    """slack: earliest deadline first, when feasible. SPT's plan, unless an object that plan
    would leave unreachable (its window in the workspace closes before the robot could reach it
    after the plan) can be sorted now with SPT's object still reachable after it: then the
    earliest-deadline such object. Windows and reachability come from the pipeline's cheap
    tests and bounds (:mod:`raapwaste_scheduler.horizon`); the plans are exact."""

    name: str = 'slack'
    description: str = 'least slack (earliest deadline first, when feasible)'

    def choose(self, ev: Evaluator) -> ManipulationPlan | None:
        spt = next(ev.by_duration(), None)
        if spt is None:
            return None
        window = horizon.windows(ev)
        then = horizon.start_after(ev, spt)
        urgent = sorted((window[o.candidate.object_id].close_s, o.arrival, o)
                        for o in ev.objects if o.candidate.object_id != spt.object_id
                        and math.isfinite(window[o.candidate.object_id].close_s))
        kept = [o for o in ev.objects if o.candidate.object_id == spt.object_id]
        tried = 0
        for _, _, obj in urgent:
            if tried >= _SLACK_TRIES:
                break
            w = window[obj.candidate.object_id]
            if horizon.earliest_end_s(ev, then, obj, w) is not None or \
                    horizon.earliest_end_s(ev, ev.start, obj, w) is None:
                continue  # not lost after SPT's plan, or out of reach now anyway
            tried += 1
            plan = next(ev.by_duration([obj]), None)
            if plan is not None and horizon.earliest_end_s(
                    ev, horizon.start_after(ev, plan), kept[0],
                    window[spt.object_id]) is not None:
                return plan
        return spt


@dataclass(frozen=True)
class _Path:
    """A sequence of picks in the look-ahead: where the robot rests after it, and since
    when; the objects picked; its first object."""

    start: StartState
    picked: frozenset[int]
    end_s: float
    first: int


@dataclass(frozen=True)
class Lookahead:
    """lookahead: a rolling horizon. The first pick of the best sequence of
    ``lookahead_horizon`` picks, by beam search over the visible queue (``lookahead_beam``
    sequences kept at each step) with each object's earliest pick by the pipeline's cheap
    tests and lower bounds (:mod:`raapwaste_scheduler.horizon`). A sequence scores its picks
    less the objects it leaves behind (their windows closed before its end), then its end,
    earliest best. The first pick's plan is then the exact shortest plan of that object (SPT's
    when it has none)."""

    name: str = 'lookahead'
    description: str = 'rolling horizon: best sequence of the next H picks (beam search)'

    def choose(self, ev: Evaluator) -> ManipulationPlan | None:
        c = ev.pipeline.config
        window = horizon.windows(ev)
        lead_s = c.min_lead_s
        beam = [_Path(ev.start, frozenset(), ev.start.t_s, -1)]
        best: _Path | None = None
        for _ in range(c.lookahead_horizon):
            grown = []
            for path in beam:
                for obj in ev.objects:
                    oid = obj.candidate.object_id
                    if oid in path.picked:
                        continue
                    end_s = horizon.earliest_end_s(ev, path.start, obj, window[oid])
                    if end_s is None:
                        continue
                    q_end = horizon.place_end_q(ev.pipeline, ev.pipeline.bin_for(
                        obj.projections[0])) if obj.projections else None
                    if q_end is not None:
                        grown.append(_Path(StartState(q_end, end_s + c.handover_margin_s),
                                           path.picked | {oid}, end_s,
                                           oid if path.first < 0 else path.first))
            if not grown:
                break
            grown.sort(key=lambda p: self._score(p, window, lead_s), reverse=True)
            beam = grown[:c.lookahead_beam]
            if best is None or self._score(beam[0], window, lead_s) > \
                    self._score(best, window, lead_s):
                best = beam[0]
        if best is not None:
            chosen = [o for o in ev.objects if o.candidate.object_id == best.first]
            plan = next(ev.by_duration(chosen), None)
            if plan is not None:
                return plan
        return next(ev.by_duration(), None)

    @staticmethod
    def _score(path: _Path, window: dict[int, horizon.Window], lead_s: float
               ) -> tuple[int, float]:
        left = sum(1 for oid, w in window.items() if oid not in path.picked
                   and -math.inf < w.close_s < path.start.t_s + lead_s)
        return len(path.picked) - left, -path.end_s


def _distance(ev: Evaluator, obj: ObjectCandidates) -> float:
    """Distance from the tool to the object's grasp at its first projection."""
    return float(np.linalg.norm(obj.projections[0].conveyor_T_grasp[:3, 3] - ev.tool_position)
                 ) if obj.projections else float('inf')


RULES: dict[str, Rule] = {rule.name: rule for rule in (
    FirstFeasible('fifo', lambda ev, obj: obj.arrival, 'first in, first out'),
    FirstFeasible('lifo', lambda ev, obj: -obj.arrival, 'last in, first out'),
    RankedByDuration('spt', 0, 'shortest processing time'),
    RankedByDuration('sspt', 1, 'second shortest processing time'),
    Longest(),
    FirstFeasible('sd', _distance, 'shortest distance from the tool'),
    FirstFeasible('ld', lambda ev, obj: -_distance(ev, obj), 'longest distance from the tool'),
    LeastSlack(),
    Lookahead(),
)}


def get_rule(name: str) -> Rule:
    """The registered rule called ``name`` (case-insensitive)."""
    try:
        return RULES[name.lower()]
    except KeyError:
        raise UnknownRuleError(f'unknown rule {name!r}; known: {sorted(RULES)}') from None
