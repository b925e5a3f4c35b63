"""Helpers shared by 4-axis robots (x, y, z, rotation about z): delta, gantry, SCARA-like.

Their tool always points straight down (tool z along -z of the base frame) and turns about z.
A requested pose tilted by no more than ``max_tool_tilt_rad`` (YAML ``workspace``) is accepted
and solved with the tool straight down at the same yaw, so grasp poses with a tiny numerical
tilt are not lost; a larger tilt is ``ORIENTATION_NOT_ALLOWED``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from raapwaste_robots.base import TWO_PI, BaseRobotModel, SolveOutcome, surely_rigid
from raapwaste_robots.model import FloatArray, UnreachableReason
from raapwaste_robots.transforms import Affine12

FLIP_X = np.diag([1.0, -1.0, -1.0, 1.0])
"""Rx(pi): a frame z up turned into a tool frame z down."""


def down_pose(x: float, y: float, z: float, yaw: float) -> FloatArray:
    """``base_T_flange`` with the flange at (x, y, z), z axis straight down, x at ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0, x], [s, -c, 0.0, y], [0.0, 0.0, -1.0, z],
                     [0.0, 0.0, 0.0, 1.0]])


def split_down_pose(base_T_flange: FloatArray) -> tuple[float, float, float, float, float]:
    """(x, y, z, yaw, tilt) of a flange pose; yaw of its x axis about the base z, tilt in rad."""
    return split_down_pose12([v for row in base_T_flange[:3].tolist() for v in row])


def split_down_pose12(base_T_flange12: Affine12) -> tuple[float, float, float, float, float]:
    """:func:`split_down_pose` of a pose in the 12-float format."""
    r00, _, r02, x, r10, _, r12, y, _, _, r22, z = base_T_flange12
    tilt = math.atan2(math.hypot(r02, r12), -r22)
    return x, y, z, math.atan2(r10, r00), tilt


class FourAxisModel(BaseRobotModel):
    """A robot whose tool points straight down and turns about z (x, y, z, yaw joints last).

    Subclasses set ``max_tilt_rad`` and ``kind_name`` and solve the down-pointing pose in
    :meth:`solve_down`; the tilt check and both whole-turn variants of the yaw are here.
    """

    max_tilt_rad: float = 0.0
    kind_name: str = '4-axis robot'

    def solve_flange(self, base_T_flange: FloatArray, hint: Sequence[float] | None
                     ) -> SolveOutcome:
        """The first three joints and both whole-turn variants of the yaw within ±2 pi."""
        return self._solve12([v for row in base_T_flange[:3].tolist() for v in row], hint)

    def _solve12(self, base_T_flange12: Affine12, hint: Sequence[float] | None
                 ) -> SolveOutcome:
        x, y, z, yaw, tilt = split_down_pose12(base_T_flange12)
        if tilt > self.max_tilt_rad:
            return SolveOutcome([], UnreachableReason.ORIENTATION_NOT_ALLOWED,
                                f'tool tilted {tilt:.3g} rad; a {self.kind_name} only turns '
                                f'about z (tolerance {self.max_tilt_rad} rad)')
        first, reason, why = self.solve_down(x, y, z)
        if not first:
            return SolveOutcome([], reason, why)
        other = yaw - TWO_PI if yaw > 0.0 else yaw + TWO_PI
        return SolveOutcome([first + [yaw], first + [other]])

    def solve_down(self, x: float, y: float, z: float
                   ) -> tuple[list[float], UnreachableReason | None, str]:
        """The first three joints for the flange at (x, y, z) pointing down, or the reason."""
        raise NotImplementedError

    # -- the optional vectorised helpers, from the subclass's closed forms --------------------
    def down_joints(self, x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray:
        """:meth:`solve_down`'s first three joints for many flange positions (m,) at once,
        shape (m, 3); NaN where not known (this default: none known, only the yaw is), +inf
        where there is surely no solution."""
        return np.full((len(x), 3), math.nan)

    def down_margins(self, x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray | None:
        """:meth:`solve_down`'s tests for many flange positions (m,) at once as the least
        signed margin (> 0: passes, < 0: fails, both but for round-off); None when the
        subclass offers none (this default)."""
        return None

    def partial_ik(self, conveyor_T_tcp: FloatArray) -> FloatArray | None:
        """One row per pose: :meth:`down_joints` and the yaw (up to whole turns); +inf
        throughout where :meth:`down_joints` says there is no solution."""
        f = self._flanges(conveyor_T_tcp)
        rows = np.empty((len(f), 1, 4))
        with np.errstate(invalid='ignore'):
            rows[:, 0, :3] = self.down_joints(f[:, 0, 3], f[:, 1, 3], f[:, 2, 3])
            rows[:, 0, 3] = np.arctan2(f[:, 1, 0], f[:, 0, 0])
        rows[np.isposinf(rows).any(axis=2)] = math.inf
        return rows

    def workspace_margins(self, conveyor_T_tcp: FloatArray) -> FloatArray | None:
        """:meth:`workspace` (the tilt test, then :meth:`down_margins`) for many poses at
        once; NaN for a pose that is not surely a rigid transform."""
        poses = np.asarray(conveyor_T_tcp, dtype=float)
        rigid = surely_rigid(poses)
        with np.errstate(invalid='ignore', over='ignore'):
            # the flange's z axis and origin in the base frame: two columns of base_T_flange,
            # not the whole product (a pose that is not rigid is masked at the end)
            (ax, ay, az), (x, y, z) = (self._base_inv[:3] @ (poses @ self._tcp_inv[:, 2:])).T
            down = self.down_margins(x, y, z)
            if down is None:
                return None
            # the tilt of split_down_pose12
            margin = np.minimum(self.max_tilt_rad - np.arctan2(np.hypot(ax, ay), -az), down)
        return np.where(rigid, margin, math.nan)
