"""Sim-clock timers for the tree: py_trees' Timer and Timeout read the wall clock.

Both take the injected :class:`~raapwaste_bt.ports.Clock`, so under ``use_sim_time`` they run
at the simulation's pace (fast or paused), and in tests on a fake clock.
"""

from __future__ import annotations

import py_trees

from raapwaste_bt.ports import Clock


class _Deadline:
    """A deadline ``duration_s`` after :meth:`initialise`, on ``clock``."""

    _clock: Clock
    _duration_s: float
    _finish_s: float = 0.0

    def initialise(self) -> None:
        self._finish_s = self._clock.now_s() + self._duration_s


class SimTimer(_Deadline, py_trees.behaviour.Behaviour):
    """RUNNING for ``duration_s`` of the clock after it starts, then SUCCESS."""

    def __init__(self, name: str, clock: Clock, duration_s: float) -> None:
        super().__init__(name)
        self._clock = clock
        self._duration_s = duration_s

    def update(self) -> py_trees.common.Status:
        remaining_s = self._finish_s - self._clock.now_s()
        if remaining_s <= 0.0:
            self.feedback_message = 'done'
            return py_trees.common.Status.SUCCESS
        self.feedback_message = f'{remaining_s:.2f} s left'
        return py_trees.common.Status.RUNNING


class SimTimeout(_Deadline, py_trees.decorators.Decorator):
    """FAILURE (and the child stopped) when the child runs longer than ``duration_s``."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, clock: Clock,
                 duration_s: float) -> None:
        super().__init__(name=name, child=child)
        self._clock = clock
        self._duration_s = duration_s

    def update(self) -> py_trees.common.Status:
        if self.decorated.status in (py_trees.common.Status.SUCCESS,
                                     py_trees.common.Status.FAILURE):
            self.feedback_message = self.decorated.feedback_message
            return self.decorated.status
        if self._clock.now_s() >= self._finish_s:
            self.feedback_message = f'timed out after {self._duration_s} s'
            self.decorated.stop(py_trees.common.Status.INVALID)
            return py_trees.common.Status.FAILURE
        return py_trees.common.Status.RUNNING
