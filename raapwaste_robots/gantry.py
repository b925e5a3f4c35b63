"""A 4-axis Cartesian gantry over the belt: prismatic x, y, z and a rotation about z.

Added only through the robot interface (this module, ``config/robots/gantry.yaml`` and
``urdf/gantry.urdf``): the loader finds it from its YAML, collision shapes come from its URDF
through :class:`~raapwaste_robots.fourdof.FourAxisModel`.

Joints: ``gantry_x`` (bridge along the belt), ``gantry_y`` (carriage across it), ``gantry_z``
(the column's extension DOWN from the bridge, m) and ``gantry_rz`` (tool yaw). In the base frame
(z up at the bridge's zero), the flange is at ``(x, y, -z - column_m)`` pointing down, turned by
``rz``. Inverse kinematics is unique up to whole turns of ``rz``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from raapwaste_robots.base import RobotSpec
from raapwaste_robots.fourdof import FourAxisModel, down_pose
from raapwaste_robots.model import FloatArray, UnreachableReason, WorkspaceCheck
from raapwaste_robots.transforms import valid_pose12


class GantryModel(FourAxisModel):
    """The Cartesian gantry behind :class:`~raapwaste_robots.model.RobotModel`."""

    kind_name = 'gantry'

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        self.column_m = spec.kinematics.real('column_m', 0.0, 3.0)
        self.max_tilt_rad = spec.workspace.real('max_tool_tilt_rad', 0.0, 0.5)
        self._stroke = np.array([self._lower_tol[:3], self._upper_tol[:3]])[:, :, None]

    def flange_in_base(self, q: Sequence[float] | FloatArray) -> FloatArray:
        """``base_T_flange``: the column's end, z down, turned by ``q[3]``."""
        return down_pose(float(q[0]), float(q[1]), -float(q[2]) - self.column_m, float(q[3]))

    def solve_down(self, x: float, y: float, z: float
                   ) -> tuple[list[float], UnreachableReason | None, str]:
        """The prismatic positions for the flange at (x, y, z), or the axis out of its stroke."""
        q = [x, y, -z - self.column_m]
        for i, name in enumerate(('x', 'y', 'z')):
            if not self._lower_tol[i] <= q[i] <= self._upper_tol[i]:
                return [], UnreachableReason.OUTSIDE_ENVELOPE, (
                    f'axis {name} would be at {q[i]:.4f} m, outside '
                    f'[{self._lower[i]}, {self._upper[i]}] m')
        return q, None, ''

    def down_joints(self, x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray:
        """The axis positions of :meth:`solve_down` (the whole solution with the yaw)."""
        return np.stack([x, y, -z - self.column_m], axis=-1)

    def down_margins(self, x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray | None:
        """How far inside its stroke (with :meth:`solve_down`'s slack) the nearest axis is."""
        q = np.stack([x, y, -z - self.column_m])
        return np.min(np.minimum(q - self._stroke[0], self._stroke[1] - q), axis=0)

    def workspace(self, conveyor_T_tcp: FloatArray) -> WorkspaceCheck:
        """The box of the axis strokes, tool pointing down."""
        pose12 = valid_pose12(conveyor_T_tcp)
        if pose12 is None:
            return WorkspaceCheck(False, UnreachableReason.INVALID_POSE, 'not a rigid transform')
        outcome = self._solve12(self._flange12(pose12), None)
        if not outcome.solutions:
            return WorkspaceCheck(False, outcome.reason, outcome.detail)
        return WorkspaceCheck(True)


__all__ = ['GantryModel']
