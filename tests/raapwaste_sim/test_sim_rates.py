"""Rates on the sim clock keep their configured rate between 240 Hz physics steps."""

from __future__ import annotations

import pytest

from raapwaste_sim.rates import RateSchedule

STEP_S = 1.0 / 240.0


def _count(rate_hz: float, seconds: float, step_s: float = STEP_S) -> int:
    rates = RateSchedule({'r': rate_hz})
    return sum(len(rates.due(k * step_s)) for k in range(int(round(seconds / step_s))))


@pytest.mark.parametrize('rate_hz', [100.0, 50.0, 20.0, 5.0, 30.0, 7.0])
def test_a_rate_between_steps_keeps_its_rate(rate_hz: float) -> None:
    # 100 Hz was 80 Hz and 50 Hz was 48 Hz when each period was rounded up to whole steps
    assert _count(rate_hz, 10.0) == pytest.approx(rate_hz * 10.0, abs=1)


def test_a_rate_faster_than_the_steps_fires_once_a_step() -> None:
    assert _count(1000.0, 1.0) == 240


def test_the_first_is_due_at_zero_and_each_at_its_multiples() -> None:
    rates = RateSchedule({'clock': 100.0, 'tree': 20.0})
    assert rates.due(0.0) == ['clock', 'tree']
    assert rates.due(STEP_S) == []
    assert rates.due(3 * STEP_S) == ['clock']  # 12.5 ms: the first step after 10 ms
    assert rates.is_due('tree', 0.05) and not rates.is_due('tree', 0.05)


@pytest.mark.parametrize('rate_hz', [0.0, -5.0, float('nan'), float('inf')])
def test_a_bad_rate_is_refused_by_name(rate_hz: float) -> None:
    with pytest.raises(ValueError, match="'joints'"):
        RateSchedule({'joints': rate_hz})
