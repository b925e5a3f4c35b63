"""FANUC M-3iA/6S: a 3-arm delta (parallelogram lower arms) with a wrist axis about z.

Joints: ``(theta1, theta2, theta3, theta4)``: the three arm angles (0 = upper arm horizontal,
pointing outward; positive = swinging down) and the wrist rotation of the flange about z.
Base frame: z up at the centre of the base plate, arm i's shoulder axis at radius ``R`` and
azimuth ``120 deg * (i - 1)``, the arms hanging below. The flange (platform centre, z down) is
at position ``p`` with yaw ``theta4``.

Geometry (FANUC does not publish the arm lengths; chosen here, see config/robots/delta.yaml):
base radius R = 0.23 m, platform radius r = 0.07 m, upper arm L = 0.60 m, lower arm l = 1.10 m.
They were found by a grid search for the shortest arms (L + l) whose envelope, with the arm
angle limits [-0.6, 1.6] rad and a transmission angle |sin| >= 0.25 between upper and lower
arm (away from the parallel singularity), contains the data sheet's working range, a cylinder
of diameter 1350 mm and height 500 mm (the M-3iA/6S data sheet), with 15 mm of radial margin.
That cylinder's top lies 0.79 m below the base plate. Only R - r enters the kinematics; the
two radii were set from the M-3iA's visible base and platform proportions.

Inverse kinematics, arm by arm: in arm i's plane, the elbow E = (R + L cos t, -L sin t) must lie
at distance l from the platform joint P = p + r u_i, which gives A cos t + B sin t = K with a
closed-form solution; the elbow-out branch is the machine's. Forward kinematics: the platform
centre is the lower intersection of three spheres of radius l about E_i - r u_i (trilateration).
Workspace = that cylinder intersected with the true envelope (joint limits and transmission).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from raapwaste_robots.base import TWO_PI, RobotSpec
from raapwaste_robots.fourdof import FourAxisModel, down_pose
from raapwaste_robots.model import (
    CollisionShape,
    FloatArray,
    RobotError,
    ShapeKind,
    UnreachableReason,
    WorkspaceCheck,
)
from raapwaste_robots.transforms import Affine12, compose12, valid_pose12

ENVELOPE_TOL_M = 1e-9
"""Slack on the working cylinder so poses on its surface count as inside."""


class DeltaAssemblyError(RobotError, ValueError):
    """The three arms cannot close the mechanism at the given arm angles."""


class DeltaModel(FourAxisModel):
    """The delta behind :class:`~raapwaste_robots.model.RobotModel`."""

    kind_name = 'delta'

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        kin = spec.kinematics
        self.base_radius_m = kin.real('base_radius_m', 0.01, 2.0)
        self.platform_radius_m = kin.real('platform_radius_m', 0.0, self.base_radius_m)
        self.upper_arm_m = kin.real('upper_arm_m', 0.05, 3.0)
        self.lower_arm_m = kin.real('lower_arm_m', self.upper_arm_m * 0.5, 5.0)
        self.min_transmission_sin = kin.real('min_transmission_sin', 0.0, 1.0)
        self.arm_radius_m = kin.real('arm_collision_radius_m', 0.005, 0.2)
        work = spec.workspace
        self.envelope_radius_m = work.real('radius_m', 0.05, 3.0)
        self.envelope_z_top_m = work.real('z_top_m', -5.0, 0.0)
        self.envelope_height_m = work.real('height_m', 0.01, 3.0)
        self.max_tilt_rad = work.real('max_tool_tilt_rad', 0.0, 0.5)
        self._dr = self.base_radius_m - self.platform_radius_m
        self._axes = [(math.cos(a), math.sin(a)) for a in (0.0, TWO_PI / 3, 2 * TWO_PI / 3)]
        self._cos_sin = np.array(self._axes).T[:, :, None]  # (cos, sin) x arm x 1
        self._arm_limits = np.array([self._lower[:3], self._upper[:3]])[:, :, None]
        self._arm_names = [f'{part}_{i + 1}' for part in ('upper_arm', 'lower_arm')
                           for i in range(3)]
        self._shape_meta = (
            [(name, ShapeKind.CAPSULE, (self.arm_radius_m, self.upper_arm_m))
             for name in self._arm_names[:3]]
            + [(name, ShapeKind.CAPSULE, (self.arm_radius_m, self.lower_arm_m))
               for name in self._arm_names[3:]]
            + [('platform', ShapeKind.CYLINDER, (self.platform_radius_m + 0.02, 0.05))]
            + [(s.name, s.kind, s.params) for s in spec.gripper.collision])

    # -- kinematics -----------------------------------------------------------------------------
    def elbows(self, q: Sequence[float] | FloatArray) -> list[tuple[float, float, float]]:
        """Elbow positions in the base frame for arm angles ``q[:3]``."""
        out = []
        for (cx, sx), t in zip(self._axes, (q[0], q[1], q[2])):
            reach = self.base_radius_m + self.upper_arm_m * math.cos(t)
            out.append((reach * cx, reach * sx, -self.upper_arm_m * math.sin(t)))
        return out

    def platform_position(self, q: Sequence[float] | FloatArray) -> tuple[float, float, float]:
        """Flange (platform centre) position in the base frame; forward kinematics.

        Raises:
            DeltaAssemblyError: the arm angles do not close the mechanism.
        """
        r, ll = self.platform_radius_m, self.lower_arm_m
        centres = [(ex - r * cx, ey - r * sx, ez)
                   for (ex, ey, ez), (cx, sx) in zip(self.elbows(q), self._axes)]
        (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = centres
        ux, uy, uz = x2 - x1, y2 - y1, z2 - z1
        d = math.sqrt(ux * ux + uy * uy + uz * uz)
        if d < 1e-12:
            raise DeltaAssemblyError(f'arms coincide at q = {list(q)}')
        ux, uy, uz = ux / d, uy / d, uz / d
        wx, wy, wz = x3 - x1, y3 - y1, z3 - z1
        i = ux * wx + uy * wy + uz * wz
        vx, vy, vz = wx - i * ux, wy - i * uy, wz - i * uz
        j = math.sqrt(vx * vx + vy * vy + vz * vz)
        if j < 1e-12:
            raise DeltaAssemblyError(f'sphere centres collinear at q = {list(q)}')
        vx, vy, vz = vx / j, vy / j, vz / j
        # Equal radii: the intersection lies at x = d/2 along u, y along v.
        x = d / 2.0
        y = (i * i + j * j - 2.0 * i * x) / (2.0 * j)
        h2 = ll * ll - x * x - y * y
        if h2 < 0.0:
            raise DeltaAssemblyError(f'lower arms too short to close at q = {list(q)}')
        h = math.sqrt(h2)
        nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        if nz > 0.0:  # the platform hangs below: take the solution with the lower z
            nx, ny, nz = -nx, -ny, -nz
        return (x1 + x * ux + y * vx + h * nx, y1 + x * uy + y * vy + h * ny,
                z1 + x * uz + y * vz + h * nz)

    def flange_in_base(self, q: Sequence[float] | FloatArray) -> FloatArray:
        """``base_T_flange``: platform centre, z down, turned by the wrist angle."""
        x, y, z = self.platform_position(q)
        return down_pose(x, y, z, float(q[3]))

    def arm_angles(self, x: float, y: float, z: float) -> tuple[list[float], str]:
        """Inverse kinematics of the position: three arm angles, or ``[]`` and why not."""
        angles = []
        big_l, ll = self.upper_arm_m, self.lower_arm_m
        for arm, (cx, sx) in enumerate(self._axes):
            # The platform joint in arm i's plane (x outward, y tangential, z up).
            px = cx * x + sx * y + self.platform_radius_m - self.base_radius_m
            py = -sx * x + cx * y
            k = (px * px + py * py + z * z + big_l * big_l - ll * ll) / (2.0 * big_l)
            rho = math.hypot(px, z)
            if rho < 1e-12 or abs(k) > rho:
                return [], f'arm {arm + 1} cannot reach (|K| = {abs(k):.4f} > {rho:.4f} m)'
            t = math.atan2(-z, px) - math.acos(k / rho)  # elbow-out branch
            ex, ez = big_l * math.cos(t), -big_l * math.sin(t)
            # Transmission: |sin| of the angle between upper arm and lower arm.
            lx, ly, lz = px - ex, py, z - ez
            cross = math.sqrt((ez * ly) ** 2 + (ex * lz - ez * lx) ** 2 + (ex * ly) ** 2)
            if cross / (big_l * ll) < self.min_transmission_sin:
                return [], f'arm {arm + 1} near the parallel singularity'
            angles.append(t)
        return angles, ''

    def solve_down(self, x: float, y: float, z: float
                   ) -> tuple[list[float], UnreachableReason | None, str]:
        """The arm angles for the platform at (x, y, z), or the reason there are none."""
        outside = self._outside_cylinder(x, y, z)
        if outside:
            return [], UnreachableReason.OUTSIDE_ENVELOPE, outside
        arms, why = self.arm_angles(x, y, z)
        if not arms:
            reason = (UnreachableReason.SINGULAR if 'singular' in why
                      else UnreachableReason.OUTSIDE_ENVELOPE)
            return [], reason, why
        return arms, None, ''

    def _arm_planes(self, x: FloatArray, y: FloatArray, z: FloatArray
                    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:meth:`arm_angles`' terms for many positions (m,) at once, per arm (3, m): the
        platform joint in the arm's plane (px, py), K and rho; the same arithmetic."""
        big_l, ll = self.upper_arm_m, self.lower_arm_m
        px = self._cos_sin[0] * x + self._cos_sin[1] * y + self.platform_radius_m - \
            self.base_radius_m
        py = -self._cos_sin[1] * x + self._cos_sin[0] * y
        k = (px * px + py * py + z * z + big_l * big_l - ll * ll) / (2.0 * big_l)
        return px, py, k, np.hypot(px, z)

    def down_joints(self, x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray:
        """The arm angles of :meth:`arm_angles` (elbow-out); +inf where an arm surely cannot
        reach, NaN within a part in 1e9 of that (acos loses digits there)."""
        px, _, k, rho = self._arm_planes(x, y, z)
        t = np.arctan2(-z, px) - np.arccos(k / rho)
        t[~(np.abs(k) < rho * (1.0 - 1e-9))] = math.nan
        t[np.abs(k) > rho * (1.0 + 1e-9) + 1e-12] = math.inf
        return t.T

    def down_margins(self, x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray | None:
        """:meth:`solve_down`'s and :meth:`workspace`'s tests (working cylinder, each arm's
        reach, transmission and angle limits) as the least margin (m, sin or rad)."""
        z_bottom = self.envelope_z_top_m - self.envelope_height_m
        margin = np.minimum(self.envelope_radius_m + ENVELOPE_TOL_M - np.hypot(x, y),
                            np.minimum(z - (z_bottom - ENVELOPE_TOL_M),
                                       self.envelope_z_top_m + ENVELOPE_TOL_M - z))
        big_l, ll = self.upper_arm_m, self.lower_arm_m
        px, py, k, rho = self._arm_planes(x, y, z)
        t = np.arctan2(-z, px) - np.arccos(np.clip(k / rho, -1.0, 1.0))
        ex, ez = big_l * np.cos(t), -big_l * np.sin(t)
        lx, lz = px - ex, z - ez
        cross = np.sqrt((ez * py) ** 2 + (ex * lz - ez * lx) ** 2 + (ex * py) ** 2)
        arms = np.minimum(np.minimum(rho - np.abs(k), cross / (big_l * ll) -
                                     self.min_transmission_sin),
                          np.minimum(t - self._arm_limits[0], self._arm_limits[1] - t))
        return np.minimum(margin, np.min(arms, axis=0))

    def _outside_cylinder(self, x: float, y: float, z: float) -> str:
        radius = math.hypot(x, y)
        if radius > self.envelope_radius_m + ENVELOPE_TOL_M:
            return f'{radius:.4f} m from the axis > working radius {self.envelope_radius_m} m'
        z_bottom = self.envelope_z_top_m - self.envelope_height_m
        if not z_bottom - ENVELOPE_TOL_M <= z <= self.envelope_z_top_m + ENVELOPE_TOL_M:
            return (f'flange z {z:.4f} m (base frame) outside [{z_bottom:.4f}, '
                    f'{self.envelope_z_top_m:.4f}] m')
        return ''

    def workspace(self, conveyor_T_tcp: FloatArray) -> WorkspaceCheck:
        """The working cylinder intersected with the true envelope, tool pointing down."""
        pose12 = valid_pose12(conveyor_T_tcp)
        if pose12 is None:
            return WorkspaceCheck(False, UnreachableReason.INVALID_POSE, 'not a rigid transform')
        outcome = self._solve12(self._flange12(pose12), None)
        if not outcome.solutions:
            return WorkspaceCheck(False, outcome.reason, outcome.detail)
        arms = outcome.solutions[0][:3]
        if not all(lo <= t <= hi for t, lo, hi in zip(arms, self._lower, self._upper)):
            return WorkspaceCheck(False, UnreachableReason.JOINT_LIMITS, 'arm angle limits')
        return WorkspaceCheck(True)

    # -- display and collision ------------------------------------------------------------------
    def stand_in_joint_positions(self, q: Sequence[float] | FloatArray) -> dict[str, float]:
        """The open-chain stand-in (urdf/delta.urdf): prismatic x, y, z and the wrist.

        ``delta_x``, ``delta_y``, ``delta_z`` place the platform centre (flange) in the base
        frame; ``delta_wrist`` is ``q[3]``. The simulator sets these to show joint state ``q``
        (its controller integrates the delta joints and maps them through this each step).
        """
        x, y, z = self.platform_position(q)
        return {'delta_x': x, 'delta_y': y, 'delta_z': z, 'delta_wrist': float(q[3])}

    def collision_poses12(self, q: Sequence[float] | FloatArray) -> list[Affine12]:
        """Upper and lower arms as capsules, the platform, then the gripper."""
        x, y, z = self.platform_position(q)
        base = self._base12
        out = []
        lower = []
        for (cx, sx), (ex, ey, ez) in zip(self._axes, self.elbows(q)):
            shoulder = (self.base_radius_m * cx, self.base_radius_m * sx, 0.0)
            joint = (x + self.platform_radius_m * cx, y + self.platform_radius_m * sx, z)
            out.append(compose12(base, _segment12(shoulder, (ex, ey, ez))))
            lower.append(compose12(base, _segment12((ex, ey, ez), joint)))
        out += lower
        flange = compose12(base, [float(v) for v in down_pose(x, y, z, float(q[3]))[:3].ravel()])
        out.append(compose12(flange, [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
                                      0.0, 0.0, 1.0, -0.025]))
        tcp = compose12(flange, self._tcp12)
        out += [compose12(tcp, g) for g in self._gripper_table]
        return out

    def collision_shapes(self, q: FloatArray) -> tuple[CollisionShape, ...]:
        """The arms, platform and gripper as primitives in the conveyor frame."""
        poses = self.collision_poses12(q)
        return tuple(CollisionShape(name, kind, params,
                                    np.array([p[0:4], p[4:8], p[8:12], [0.0, 0.0, 0.0, 1.0]]))
                     for (name, kind, params), p in zip(self._shape_meta, poses))


def _segment12(a: tuple[float, float, float], b: tuple[float, float, float]) -> Affine12:
    """A frame centred between ``a`` and ``b`` with z along ``b - a`` (for a capsule)."""
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    zx, zy, zz = dx / n, dy / n, dz / n
    # Any x perpendicular to z: cross with the world axis least aligned with z.
    if abs(zx) < 0.9:
        xx, xy, xz = 0.0, zz, -zy  # (1, 0, 0) x z
    else:
        xx, xy, xz = -zz, 0.0, zx  # (0, 1, 0) x z
    m = math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx / m, xy / m, xz / m
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    return [xx, yx, zx, (a[0] + b[0]) / 2, xy, yy, zy, (a[1] + b[1]) / 2,
            xz, yz, zz, (a[2] + b[2]) / 2]
