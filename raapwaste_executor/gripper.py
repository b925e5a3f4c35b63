"""The one common gripper interface: finger = opening setpoint, vacuum = target pressure.

Every gripper, whatever its kind, takes the same :class:`GripperCommand`; a finger gripper acts
on ``opening_m`` (and ``max_effort_n``), a vacuum gripper on ``pressure_pa``. The executor only
sees this protocol, so a new gripper is a new implementation, not a change of the executor.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from raapwaste_executor.records import GripperReply
from raapwaste_robots.model import GripperKind
from raapwaste_robots.plans import GripperAction, GripperCommand


class GripperInterface(Protocol):
    """A gripper driven through the common command, answering asynchronously."""

    def command(self, command: GripperCommand,
                on_done: Callable[[GripperReply], None]) -> None:
        """Send ``command``; call ``on_done`` once with the reply (never block)."""
        ...


def release_command(kind: GripperKind, open_m: float) -> GripperCommand:
    """The command that lets go of whatever is held: open the fingers to ``open_m`` (the
    gripper model's stroke, to let go of anything) or vent to ambient."""
    if kind is GripperKind.FINGER:
        return GripperCommand(GripperAction.RELEASE, opening_m=open_m)
    return GripperCommand(GripperAction.RELEASE, pressure_pa=0.0)
