"""Gripper commands timed on the sim clock, as a robot controller's motion-synchronised I/O.

A real cell does not switch its tool when a message happens to arrive: the robot controller
fires the tool's output on its own timeline, with the motion (ABB's ``TriggIO``/``TriggL``,
KUKA's ``TRIGGER WHEN``, Fanuc's time-before/after). The sim's ``/gripper/command`` does the
same with ``execute_at`` (sim time), so a command sent ahead acts exactly when the motion
reaches the boundary, whatever the round trip of the service.

The rules, kept as simple as those controllers':

* A command for a time in the future waits in the queue and is applied at the first step whose
  time ``t`` (the clock before the step) satisfies ``t >= execute_at``: that step runs with it,
  as it would with a command applied at once between two steps.
* A command without a time (zero) or for a time already passed is applied at once (the answer
  says when it was due).
* Queued commands are applied in time order, those for the same time in arrival order. A newer
  command never replaces a queued one: each is an event on the timeline, as a trigger of a
  motion instruction is. (An immediate command therefore does not cancel later ones.)
* ``clear`` drops every queued command first: the triggers of a stopped or cancelled motion are
  void (the executor sends it on every stop of a plan that queued commands).

A command is checked when it arrives (a bad one is refused then), so a queued command does not
fail later, when nobody waits for an answer.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass

from raapwaste_sim.gripper import GripperCommand, GripperCommandError, SimGripper

TIME_EPS_S = 1e-9
"""Round-off allowance of ``t >= execute_at`` (the clock is steps x time step)."""


@dataclass(frozen=True)
class Acceptance:
    """How a command was taken: ``queued`` for later, or applied; ``message`` says more."""

    queued: bool
    message: str


class GripperSchedule:
    """The gripper's queue of timed commands (owned by whoever steps the world)."""

    def __init__(self) -> None:
        self._heap: list[tuple[float, int, GripperCommand]] = []
        self._order = itertools.count()
        self.applied_on_time = 0
        """Queued commands applied at their time."""
        self.dropped = 0
        """Queued commands dropped by a clear."""

    def __len__(self) -> int:
        return len(self._heap)

    @property
    def next_s(self) -> float:
        """The time of the next queued command (inf: none)."""
        return self._heap[0][0] if self._heap else math.inf

    def submit(self, gripper: SimGripper, command: GripperCommand | None, execute_at_s: float,
               now_s: float, clear: bool = False) -> Acceptance:
        """Queue ``command`` for ``execute_at_s``, or apply it now if that is not in the future.

        Args:
            gripper: The gripper to drive.
            command: The setpoint; None = nothing to do (ACTION_NONE, a cup's PREPARE).
            execute_at_s: Sim time to apply it at; 0 = at once.
            now_s: The sim clock now.
            clear: Drop every queued command first.

        Raises:
            GripperCommandError: A bad time or a command that does not fit the gripper (the
                clear, if asked, has happened).
        """
        notes = []
        if clear:
            dropped = self.clear()
            notes.append(f'{dropped} queued command(s) dropped')
        if not (math.isfinite(execute_at_s) and execute_at_s >= 0.0):
            raise GripperCommandError(f'execute_at must be a finite time >= 0 s, got '
                                      f'{execute_at_s}')
        if command is None:
            return Acceptance(False, '; '.join(notes))
        gripper.check(command)
        if execute_at_s > now_s + TIME_EPS_S:
            heapq.heappush(self._heap, (execute_at_s, next(self._order), command))
            notes.append(f'queued for t = {execute_at_s:.4f} s (now {now_s:.4f} s)')
            return Acceptance(True, '; '.join(notes))
        gripper.command(command)
        if execute_at_s > 0.0:
            notes.append(f'execute_at {execute_at_s:.4f} s had passed (now {now_s:.4f} s): '
                         'applied at once')
        return Acceptance(False, '; '.join(notes))

    def apply_due(self, gripper: SimGripper, t_s: float) -> int:
        """Apply every queued command due at ``t_s`` (call before the step from ``t_s``);
        returns how many."""
        applied = 0
        while self._heap and self._heap[0][0] <= t_s + TIME_EPS_S:
            _, _, command = heapq.heappop(self._heap)
            gripper.command(command)  # checked on arrival: it fits
            applied += 1
        self.applied_on_time += applied
        return applied

    def clear(self) -> int:
        """Drop every queued command; returns how many."""
        dropped = len(self._heap)
        self._heap.clear()
        self.dropped += dropped
        return dropped
