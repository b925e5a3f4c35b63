"""Lock-step pacing: the sim's clock never runs ahead of the slowest node by more than a bound.

Each node of the closed loop reports the sim time its work has reached (``/raapwaste/pace``,
:mod:`raapwaste_runtime.pacing`): its clock when it is idle; while the scheduler plans, the
time the request came in plus the planning's CPU time × ``planning_time_scale`` (planning
takes the sim time it would take in the cell, however fast the sim runs and however loaded
the machine is). Before each batch
of physics steps the sim asks :meth:`Pacer.may_advance_to`; when a node lags, the sim waits
for it, as a lock-step simulator waits for its controllers. A node that stays silent longer
than ``silence_timeout_s`` of wall time stops holding the sim back (it is counted, and the
trial is no longer valid). The figures (:meth:`Pacer.summary`) go into the trial's report.

Plain Python: the sim node feeds it the reports and the wall clock.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from raapwaste_sim.config import check_range

STEPS_PER_BATCH = 4
"""Physics steps the sim runs per look at the pace (and per hold of its lock)."""


def smallest_lag_s(clock_period_s: float, time_step_s: float) -> float:
    """The lag bound below which the paced sim would wait forever: a node reports no later
    time than the last ``/clock`` it heard, up to a clock period behind the sim, and the sim
    asks to go a whole batch of steps further."""
    return clock_period_s + STEPS_PER_BATCH * time_step_s


@dataclass(frozen=True)
class PaceConfig:
    """Who holds the sim back, and by how much.

    Attributes:
        nodes: Names of the nodes that report their pace; empty = no pacing.
        max_lag_s: Sim time the clock may run ahead of the slowest of them.
        silence_timeout_s: Wall time after which a silent node no longer holds the sim back.
    """

    nodes: tuple[str, ...] = ()
    max_lag_s: float = 0.05
    silence_timeout_s: float = 10.0

    def __post_init__(self) -> None:
        check_range('pace.max_lag_s', self.max_lag_s, 1e-3, 10.0)
        check_range('pace.silence_timeout_s', self.silence_timeout_s, 0.1, 3600.0)


@dataclass
class _Node:
    reached_s: float = -math.inf  # the sim time its work has reached
    heard_wall_s: float | None = None  # wall time of its last report
    max_lag_s: float = 0.0  # largest lag the clock ran at (never past the bound)
    held_wall_s: float = 0.0  # wall time the sim waited for it
    silent: bool = False


@dataclass
class Pacer:
    """The pace of every node named in ``config``, and the sim's waits for them."""

    config: PaceConfig
    _nodes: dict[str, _Node] = field(init=False)
    _started_wall_s: float | None = field(default=None, init=False)
    waits: int = field(default=0, init=False)
    waited_wall_s: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        self._nodes = {name: _Node() for name in self.config.nodes}

    @property
    def enabled(self) -> bool:
        return bool(self._nodes)

    def report(self, node: str, reached_s: float, wall_s: float) -> bool:
        """Node ``node`` says its work has reached ``reached_s``; False for a node not paced."""
        state = self._nodes.get(node)
        if state is None or not math.isfinite(reached_s):
            return False
        state.reached_s = max(state.reached_s, reached_s)
        state.heard_wall_s = wall_s
        return True

    def may_advance_to(self, t_s: float, wall_s: float) -> bool:
        """Whether the clock may go on to ``t_s`` now; records the lags it then runs at.

        Before every paced node has reported once, the sim waits (the graph is starting),
        up to the silence timeout from the first call.
        """
        if self._started_wall_s is None:
            self._started_wall_s = wall_s
        holding = []
        for state in self._nodes.values():
            if state.silent:
                continue
            heard = state.heard_wall_s if state.heard_wall_s is not None else self._started_wall_s
            if wall_s - heard > self.config.silence_timeout_s:
                state.silent = True  # it no longer holds the sim back
                continue
            if t_s - state.reached_s > self.config.max_lag_s:
                holding.append(state)
        if holding:
            return False
        for state in self._nodes.values():  # the lags the clock runs at, within the bound
            if not state.silent and state.heard_wall_s is not None:
                state.max_lag_s = max(state.max_lag_s, t_s - state.reached_s)
        return True

    def waited(self, wall_s: float, t_s: float) -> None:
        """The sim waited ``wall_s`` before it could go on to ``t_s``: charge the nodes it
        waited for."""
        self.waits += 1
        self.waited_wall_s += wall_s
        for state in self._nodes.values():
            if not state.silent and t_s - state.reached_s > self.config.max_lag_s:
                state.held_wall_s += wall_s

    @property
    def valid(self) -> bool:
        """No paced node fell silent: the clock kept within the bound of every one."""
        return not any(state.silent for state in self._nodes.values())

    def to_values(self) -> dict[str, str]:
        """:meth:`summary` flattened into diagnostic key/values (``<node>.<figure>``)."""
        summary = self.summary()
        values = {key: str(summary[key])
                  for key in ('valid', 'max_lag_bound_s', 'waits', 'waited_wall_s')}
        for name, state in self._nodes.items():
            values[f'{name}.max_lag_s'] = str(round(state.max_lag_s, 4))
            values[f'{name}.held_wall_s'] = str(round(state.held_wall_s, 3))
            values[f'{name}.silent'] = str(state.silent)
        return values

    def summary(self) -> dict[str, object]:
        """The figures for the report: the bound, the waits, and per node its largest lag."""
        return {
            'max_lag_bound_s': self.config.max_lag_s, 'waits': self.waits,
            'waited_wall_s': round(self.waited_wall_s, 3), 'valid': self.valid,
            'nodes': {name: {'max_lag_s': round(state.max_lag_s, 4),
                             'held_wall_s': round(state.held_wall_s, 3),
                             'silent': state.silent}
                      for name, state in self._nodes.items()},
        }


def summary_from_values(values: Mapping[str, str]) -> dict[str, object]:
    """:meth:`Pacer.summary` back from :meth:`Pacer.to_values` (as the metrics node hears it)."""
    nodes: dict[str, dict[str, object]] = {}
    for key, value in values.items():
        name, _, figure = key.rpartition('.')
        if not name:
            continue
        parsed: object = value == 'True' if figure == 'silent' else float(value)
        nodes.setdefault(name, {})[figure] = parsed
    return {'max_lag_bound_s': float(values.get('max_lag_bound_s', 'nan')),
            'waits': int(values.get('waits', '0')),
            'waited_wall_s': float(values.get('waited_wall_s', '0')),
            'valid': values.get('valid') == 'True', 'nodes': nodes}
