"""Scheduling rules: small strategies over the same pipeline.

A rule gets an :class:`~raapwaste_scheduler.evaluation.Evaluator` for one decision and returns
the plan it prefers (or None). Adding a rule is one class here and one line in ``RULES``;
nothing else changes.

The paper's rules: FIFO (Algorithm 2: first feasible in arrival order, early exit), SPT
(Algorithm 3: shortest total plan over all candidates). The variants it names: LIFO, SSPT
(second shortest), LPT (longest), SD / LD (shortest / longest distance from the tool).
Durations are per object: an object's duration is that of its shortest plan.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from raapwaste_scheduler.errors import UnknownRuleError
from raapwaste_scheduler.evaluation import Evaluator, ObjectCandidates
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
)}


def get_rule(name: str) -> Rule:
    """The registered rule called ``name`` (case-insensitive)."""
    try:
        return RULES[name.lower()]
    except KeyError:
        raise UnknownRuleError(f'unknown rule {name!r}; known: {sorted(RULES)}') from None
