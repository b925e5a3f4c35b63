"""A 4-axis Cartesian gantry over the belt: prismatic x, y, z and a rotation about z.

Added only through the robot interface (this module, ``config/robots/gantry.yaml`` and
``urdf/gantry.urdf``): the loader finds it from its YAML, collision shapes come from its URDF
through :class:`~raapwaste_robots.base.BaseRobotModel`.

Joints: ``gantry_x`` (bridge along the belt), ``gantry_y`` (carriage across it), ``gantry_z``
(the column's extension DOWN from the bridge, m) and ``gantry_rz`` (tool yaw). In the base frame
(z up at the bridge's zero), the flange is at ``(x, y, -z - column_m)`` pointing down, turned by
``rz``. Inverse kinematics is unique up to whole turns of ``rz``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from raapwaste_robots.base import TWO_PI, BaseRobotModel, RobotSpec, SolveOutcome
from raapwaste_robots.fourdof import down_pose, split_down_pose12
from raapwaste_robots.model import FloatArray, UnreachableReason, WorkspaceCheck
from raapwaste_robots.transforms import Affine12, valid_pose12


class GantryModel(BaseRobotModel):
    """The Cartesian gantry behind :class:`~raapwaste_robots.model.RobotModel`."""

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        self.column_m = spec.kinematics.real('column_m', 0.0, 3.0)
        self.max_tilt_rad = spec.workspace.real('max_tool_tilt_rad', 0.0, 0.5)

    def flange_in_base(self, q: Sequence[float]) -> FloatArray:
        """``base_T_flange``: the column's end, z down, turned by ``q[3]``."""
        return down_pose(float(q[0]), float(q[1]), -float(q[2]) - self.column_m, float(q[3]))

    def solve_flange(self, base_T_flange: FloatArray, hint: Sequence[float] | None
                     ) -> SolveOutcome:
        """The prismatic positions and both whole-turn variants of the yaw."""
        return self._solve12([v for row in base_T_flange[:3].tolist() for v in row], hint)

    def _solve12(self, base_T_flange12: Affine12, hint: Sequence[float] | None
                 ) -> SolveOutcome:
        x, y, z, yaw, tilt = split_down_pose12(base_T_flange12)
        if tilt > self.max_tilt_rad:
            return SolveOutcome([], UnreachableReason.ORIENTATION_NOT_ALLOWED,
                                f'tool tilted {tilt:.3g} rad; a gantry only turns about z')
        q = [x, y, -z - self.column_m]
        for i, name in enumerate(('x', 'y', 'z')):
            if not self._lower_tol[i] <= q[i] <= self._upper_tol[i]:
                return SolveOutcome([], UnreachableReason.OUTSIDE_ENVELOPE,
                                    f'axis {name} would be at {q[i]:.4f} m, outside '
                                    f'[{self._lower[i]}, {self._upper[i]}] m')
        other = yaw - TWO_PI if yaw > 0.0 else yaw + TWO_PI
        return SolveOutcome([q + [yaw], q + [other]])

    def partial_ik(self, conveyor_T_tcp: FloatArray) -> FloatArray | None:
        """The whole solution of each pose (one row; the yaw up to whole turns)."""
        f = self._flanges(conveyor_T_tcp)
        return np.stack([f[:, 0, 3], f[:, 1, 3], -f[:, 2, 3] - self.column_m,
                         np.arctan2(f[:, 1, 0], f[:, 0, 0])], axis=-1)[:, None, :]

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
