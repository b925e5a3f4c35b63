"""How a robot is put into the sim: its URDF, joints, base pose, tool link and gripper.

A :class:`RobotMount` is plain data, so tests can mount a URDF of their own. Use
:func:`mount_from_model` to mount a ``raapwaste_robots`` model.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from raapwaste_robots.line import shifted, shifted_shape
from raapwaste_robots.model import CollisionShape, GripperModel, RobotModel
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
        stand: The robot's static stand, conveyor frame; empty = the world adds a default one.
        velocity_limits: Per model joint, rad/s or m/s; empty = none.
        acceleration_limits: Per model joint, rad/s² or m/s²; empty = none.
        ignore_pairs: (link, stand part) names that touch by design (a base on its pedestal):
            not counted as robot-cell contacts.
    """

    urdf_path: Path
    joint_names: tuple[str, ...]
    conveyor_T_base: FloatArray
    home: FloatArray
    gripper: GripperModel
    tool_link: str = ''
    urdf_joint_map: UrdfJointMap | None = field(default=None, compare=False)
    stand: tuple[CollisionShape, ...] = ()
    velocity_limits: tuple[float, ...] = ()
    acceleration_limits: tuple[float, ...] = ()
    ignore_pairs: tuple[tuple[str, str], ...] = ()


def mount_from_model(model: RobotModel, urdf_path: Path | None = None,
                     tool_link: str | None = None) -> RobotMount:
    """Mount a ``raapwaste_robots`` model (a ``DisplayableRobot``).

    The URDF, the flange link, the stand and the stand-in joint mapping come from the model
    (``urdf_path``, ``spec.flange_link``, ``spec.stand``, ``stand_in_joint_positions``) unless
    given here.
    """
    spec = getattr(model, 'spec', None)
    path = urdf_path if urdf_path is not None else getattr(model, 'urdf_path', None)
    if path is None:
        raise ValueError(f'robot {model.name}: give urdf_path (the model names no URDF)')
    link = tool_link if tool_link is not None else getattr(spec, 'flange_link', '')
    joint_map = getattr(model, 'stand_in_joint_positions', None)
    return RobotMount(
        urdf_path=Path(path), joint_names=tuple(model.joint_names),
        conveyor_T_base=np.asarray(model.conveyor_T_base, dtype=np.float64),
        home=np.asarray(model.home, dtype=np.float64), gripper=model.gripper,
        tool_link=str(link or ''), urdf_joint_map=joint_map if callable(joint_map) else None,
        stand=tuple(getattr(spec, 'stand', ()) or ()),
        velocity_limits=tuple(map(float, model.limits.velocity)),
        acceleration_limits=tuple(map(float, model.limits.acceleration)),
        ignore_pairs=tuple(tuple(sorted(pair)) for pair in getattr(spec, 'ignore_pairs', ())
                           if len(pair) == 2))


def at_offset(mount: RobotMount, offset_m: float) -> RobotMount:
    """``mount`` and its stand moved ``offset_m`` along the belt (its place in a line:
    :mod:`raapwaste_robots.line`)."""
    if offset_m == 0.0:
        return mount
    return replace(mount, conveyor_T_base=shifted(mount.conveyor_T_base, offset_m),
                   stand=tuple(shifted_shape(s, offset_m) for s in mount.stand))
