"""SimTimer and SimTimeout follow the injected clock, not the wall clock."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from raapwaste_bt.timing import SimTimeout, SimTimer
from tests.raapwaste_bt.fakes import FakeClock


def test_sim_timer_runs_for_its_duration_of_clock_time() -> None:
    clock = FakeClock(10.0)
    timer = SimTimer('t', clock, 1.0)
    timer.tick_once()
    assert timer.status is Status.RUNNING
    clock.t_s = 10.99
    timer.tick_once()
    assert timer.status is Status.RUNNING
    clock.t_s = 11.0
    timer.tick_once()
    assert timer.status is Status.SUCCESS


def test_sim_timeout_fails_and_stops_a_child_that_runs_too_long() -> None:
    clock = FakeClock(0.0)
    child = py_trees.behaviours.Running('forever')
    timeout = SimTimeout('limit', child, clock, 2.0)
    timeout.tick_once()
    assert timeout.status is Status.RUNNING
    clock.t_s = 2.0
    timeout.tick_once()
    assert timeout.status is Status.FAILURE and child.status is Status.INVALID


def test_sim_timeout_passes_a_child_result_through() -> None:
    timeout = SimTimeout('limit', py_trees.behaviours.Success('ok'), FakeClock(), 1.0)
    timeout.tick_once()
    assert timeout.status is Status.SUCCESS
