"""How a robot is put into the sim: its URDF, joints, base pose, tool link and gripper.

A :class:`RobotMount` is plain data, so tests can mount a URDF of their own. Use
:func:`mount_from_model` to mount a ``raapwaste_robots`` model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from raapwaste_robots.model import GripperModel, RobotModel
from raapwaste_sim.trajectory import FloatArray

UrdfJointMap = Callable[[FloatArray], Mapping[str, float]]
"""Model joint positions → URDF joint positions by name (for open-chain stand-ins)."""


@dataclass(frozen=True)
class RobotMount:
    """A robot as the sim needs it.

    Attributes:
        urdf_path: The URDF to load (primitive geometry, or meshes pybullet can read).
        joint_names: The model's (and controller's) joints, in order.
        conveyor_T_base: Base pose in the conveyor frame.
        home: Initial joint positions, ordered as ``joint_names``.
        tool_link: URDF link whose frame is the flange; '' = the last link.
        gripper: The mounted gripper (its ``flange_T_tcp`` places the TCP).
        urdf_joint_map: Maps model joints onto URDF joints when they differ (the delta's
            open-chain stand-in); None = same names, same values.
    """

    urdf_path: Path
    joint_names: tuple[str, ...]
    conveyor_T_base: FloatArray
    home: FloatArray
    gripper: GripperModel
    tool_link: str = ''
    urdf_joint_map: UrdfJointMap | None = field(default=None, compare=False)


def mount_from_model(model: RobotModel, urdf_path: Path, tool_link: str = '') -> RobotMount:
    """Mount a ``raapwaste_robots`` model.

    The model may offer ``urdf_joint_positions(q) -> {urdf joint: value}`` (the delta's
    stand-in mapping); when it does, it is used as the joint map.
    """
    joint_map = getattr(model, 'urdf_joint_positions', None)
    return RobotMount(
        urdf_path=Path(urdf_path), joint_names=tuple(model.joint_names),
        conveyor_T_base=np.asarray(model.conveyor_T_base, dtype=np.float64),
        home=np.asarray(model.home, dtype=np.float64), gripper=model.gripper,
        tool_link=tool_link, urdf_joint_map=joint_map if callable(joint_map) else None)
