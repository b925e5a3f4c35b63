"""Carrying out an execution's commands: the one dispatch of the executor node and headless.

:class:`~raapwaste_executor.machine.PlanExecution` answers every event with commands. An adapter
carries them out through a :class:`CommandSink`: it sends a segment to the controller, commands
the gripper, stops the motion, and notes the end. A sink may get an answer at once: a
controller that refuses a goal on the spot, or a gripper that replies synchronously. It then
returns the machine's next commands, which are carried out in order after those already due,
so the node and the in-process executor run the same sequence.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from typing import Protocol, TypeVar

from raapwaste_executor.machine import Command, CommandGripper, Finished, SendSegment, StopMotion

E = TypeVar('E')
E_contra = TypeVar('E_contra', contravariant=True)


class CommandSink(Protocol[E_contra]):
    """Where an adapter carries out a machine's commands for one execution."""

    def send_segment(self, execution: E_contra, index: int) -> Sequence[Command]:
        """Forward segment ``index`` unchanged; the machine's answer, if there is one now."""
        ...

    def send_gripper(self, execution: E_contra, step: CommandGripper) -> Sequence[Command]:
        """Send the gripper command; the machine's answer to the reply, if it came now."""
        ...

    def stop_motion(self, execution: E_contra, step: StopMotion) -> None:
        """Cancel the controller goal and hold the position."""
        ...

    def finished(self, execution: E_contra, step: Finished) -> None:
        """The execution ended: record its outcome."""
        ...


def carry_out(sink: CommandSink[E], execution: E, commands: Iterable[Command]) -> None:
    """Carry out ``commands`` on ``sink``, and the answers they bring at once, in order."""
    queue: deque[Command] = deque(commands)
    while queue:
        command = queue.popleft()
        if isinstance(command, SendSegment):
            queue.extend(sink.send_segment(execution, command.index))
        elif isinstance(command, CommandGripper):
            queue.extend(sink.send_gripper(execution, command))
        elif isinstance(command, StopMotion):
            sink.stop_motion(execution, command)
        elif isinstance(command, Finished):
            sink.finished(execution, command)
