"""Publishers paced on the sim clock: which named rates are due after a physics step.

The sim steps at a fixed 240 Hz, so a period of 1/100 s falls between steps. Scheduling the next
publication one period after the step that made it rounds every period up to whole steps: 100 Hz
became 80 Hz (3 steps of 1/240 s) and 50 Hz became 48 Hz. Here rate ``r`` is due at the
multiples ``k / r`` of sim time: it fires at the first step at or after each, so it keeps its
rate on average, with a jitter of under a step. A rate faster than the steps fires once a step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

_EPS_S = 1e-9
"""Slack for the float sum of steps: a step that lands within this of a due time is on it."""


class RateSchedule:
    """Named rates (Hz of sim time), due from t = 0 on.

    Args:
        rates_hz: Name -> rate; each rate must be > 0 and finite.

    Raises:
        ValueError: A rate is not > 0 and finite (the message names it).
    """

    def __init__(self, rates_hz: Mapping[str, float]) -> None:
        for name, hz in rates_hz.items():
            if not (math.isfinite(hz) and hz > 0.0):
                raise ValueError(f'rate {name!r} = {hz!r} Hz: must be > 0 and finite')
        self._periods_s = {name: 1.0 / hz for name, hz in rates_hz.items()}
        self._next_s = dict.fromkeys(rates_hz, 0.0)

    def due(self, t_s: float) -> list[str]:
        """The rates due at sim time ``t_s`` (in the order given), each then set to its next
        multiple of its period after ``t_s``."""
        return [name for name in self._periods_s if self.is_due(name, t_s)]

    def is_due(self, name: str, t_s: float) -> bool:
        """Whether rate ``name`` is due at ``t_s`` (and if so, its next due time is set)."""
        period = self._periods_s[name]
        if t_s + _EPS_S < self._next_s[name]:
            return False
        self._next_s[name] = (math.floor((t_s + _EPS_S) / period) + 1) * period
        return True
