"""Universal Robots UR5e: DH forward kinematics and closed-form inverse kinematics.

Standard DH (Universal Robots' published values, read from ``config/robots/ur5e.yaml``):
d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m,
alpha = (pi/2, 0, 0, pi/2, -pi/2, 0). The flange frame is DH frame 6 (UR's ``tool0``).

The inverse kinematics follows the usual geometric decomposition for this wrist (as in
K. P. Hawkins, "Analytic inverse kinematics for the Universal Robots UR-5/UR-10 arms", 2013):
theta1 from the wrist centre (2 branches), theta5 from the tool height over the shoulder plane
(2 branches), theta6 from the tool orientation, then a planar 2R problem for theta2, theta3
(2 branches) and theta4 from the remaining rotation: up to 8 solutions. At the wrist
singularity (sin theta5 = 0) theta6 is free: the hint's theta6 (or 0) is used, so nothing is NaN.
All arithmetic is in plain floats; one call takes a few tens of microseconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from raapwaste_robots.base import BaseRobotModel, RobotSpec, SolveOutcome, surely_rigid
from raapwaste_robots.model import FloatArray, UnreachableReason, WorkspaceCheck
from raapwaste_robots.transforms import Affine12, tool_tilt, valid_pose12

SINGULAR_EPS = 1e-10
"""|sin theta5| below which the wrist counts as singular and theta6 is taken from the hint."""
DUPLICATE_TOL = 1e-9
"""Solutions closer than this (rad, max norm) on a branch boundary are reported once."""
_PLUS_MINUS = np.array([1.0, -1.0])
_ZERO_PI = np.array([0.0, math.pi])


class UR5eModel(BaseRobotModel):
    """The UR5e behind :class:`~raapwaste_robots.model.RobotModel`."""

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        kin = spec.kinematics
        self.d1 = kin.real('d1_m', 0.0, 2.0)
        self.a2 = kin.real('a2_m', -2.0, 2.0)
        self.a3 = kin.real('a3_m', -2.0, 2.0)
        self.d4 = kin.real('d4_m', 0.0, 2.0)
        self.d5 = kin.real('d5_m', 0.0, 2.0)
        self.d6 = kin.real('d6_m', 0.0, 2.0)
        work = spec.workspace
        self.reach_m = work.real('reach_m', 0.1, 3.0)
        self.max_tilt_rad = work.real('max_tool_tilt_rad', 0.0, math.pi)
        self.z_min_m = work.real('tcp_z_min_m', -5.0, 5.0)
        self._alpha = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
        self._dh_a = (0.0, self.a2, self.a3, 0.0, 0.0, 0.0)
        self._dh_d = (self.d1, 0.0, 0.0, self.d4, self.d5, self.d6)
        self._sa = tuple(round(math.sin(a)) for a in self._alpha)  # exact 0, +-1
        # the wrist centre in the tool frame (homogeneous): the flange's origin less d6 along z
        self._wrist_in_tcp = self._tcp_inv[:, 3] - self.d6 * self._tcp_inv[:, 2]
        self._ca = tuple(round(math.cos(a)) for a in self._alpha)

    # -- forward kinematics ---------------------------------------------------------------------
    def dh_frames(self, q: Sequence[float] | FloatArray) -> list[list[float]]:
        """``base_T_frame_i`` for DH frames 1..6, each a row-major 3x4 list of 12 floats."""
        # Running product in plain floats: 6 small products beat 6 numpy matmuls by ~5x.
        m = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        out = []
        for i in range(6):
            ct, st = math.cos(q[i]), math.sin(q[i])
            ca, sa, a, d = self._ca[i], self._sa[i], self._dh_a[i], self._dh_d[i]
            # A_i = [[ct, -st*ca, st*sa, a*ct], [st, ct*ca, -ct*sa, a*st], [0, sa, ca, d]]
            a00, a01, a02, a03 = ct, -st * ca, st * sa, a * ct
            a10, a11, a12, a13 = st, ct * ca, -ct * sa, a * st
            a21, a22 = sa, ca
            rows = []
            for r in range(3):
                m0, m1, m2, m3 = m[4 * r], m[4 * r + 1], m[4 * r + 2], m[4 * r + 3]
                rows += [m0 * a00 + m1 * a10, m0 * a01 + m1 * a11 + m2 * a21,
                         m0 * a02 + m1 * a12 + m2 * a22, m0 * a03 + m1 * a13 + m2 * d + m3]
            m = rows
            out.append(m)
        return out

    def flange_in_base(self, q: Sequence[float] | FloatArray) -> FloatArray:
        """``base_T_flange`` (DH frame 6, UR's ``tool0``) at joint state ``q``."""
        m = self.dh_frames(q)[5]
        return np.array([m[0:4], m[4:8], m[8:12], [0.0, 0.0, 0.0, 1.0]])

    # -- inverse kinematics ---------------------------------------------------------------------
    def solve_flange(self, base_T_flange: FloatArray, hint: Sequence[float] | None
                     ) -> SolveOutcome:
        """All (up to 8) principal solutions in [-pi, pi] for ``base_T_flange``."""
        return self._solve12([v for row in base_T_flange[:3].tolist() for v in row], hint)

    def _solve12(self, base_T_flange12: Affine12, hint: Sequence[float] | None
                 ) -> SolveOutcome:
        outcome = self._enumerate12(base_T_flange12, hint, None)
        assert isinstance(outcome, SolveOutcome)  # without a reference: every solution
        return outcome

    def _nearest12(self, base_T_flange12: Affine12, ref: list[float]) -> list[float] | None:
        """The nearest solution without the branches that cannot be nearer (see
        :meth:`_enumerate12`): the same answer as solving all and taking the nearest."""
        best = self._enumerate12(base_T_flange12, ref, ref)
        return None if isinstance(best, SolveOutcome) else best

    def _enumerate12(self, base_T_flange12: Affine12, hint: Sequence[float] | None,
                     ref: list[float] | None) -> SolveOutcome | list[float] | None:
        """All (up to 8) principal solutions in [-pi, pi] for ``base_T_flange12``; or, given
        ``ref``, the one :meth:`_nearest_within_limits` would pick among them.

        With ``ref`` the solutions are taken in the same order, each against the best so far,
        and a whole shoulder (or wrist) branch is skipped once lower bounds of its theta1 (and
        theta5) terms of the distance alone reach the best: its solutions would be dropped on
        their partial distance anyway, and solving them is most of the cost of a nearest
        solution.
        """
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = base_T_flange12
        d1, a2, a3, d4, d5, d6 = self.d1, self.a2, self.a3, self.d4, self.d5, self.d6
        # Wrist centre (origin of frame 5): back along the tool axis by d6.
        x5, y5 = px - d6 * r02, py - d6 * r12
        rad5 = math.hypot(x5, y5)
        if rad5 < d4 - 1e-12:
            return SolveOutcome([], UnreachableReason.OUTSIDE_ENVELOPE,
                                f'wrist centre {rad5:.4f} m from the base axis, inside the '
                                f'shoulder offset d4 = {d4} m')
        phi = math.atan2(y5, x5)
        psi = math.acos(min(1.0, d4 / rad5))
        sols: list[list[float]] = []
        best: list[float] | None = None
        best_d = math.inf
        elbow_fail = False
        for t1 in (phi + psi + math.pi / 2, phi - psi + math.pi / 2):
            s1, c1 = math.sin(t1), math.cos(t1)
            t1w = _wrap(t1)
            term1 = 0.0 if ref is None else self._joint_term(0, t1w, ref[0])
            if term1 >= best_d:
                if psi < DUPLICATE_TOL:
                    break
                continue
            c5 = (px * s1 - py * c1 - d4) / d6
            # |sin t5| from the other two components of the tool axis in frame 1: exact near
            # the wrist singularity where acos(c5) would lose half the digits.
            s5_abs = math.hypot(c1 * r02 + s1 * r12, r22)
            for sign5 in (1.0, -1.0):
                s5 = sign5 * s5_abs
                t5 = math.atan2(s5, max(-1.0, min(1.0, c5)))
                if ref is not None and term1 + self._joint_term(4, t5, ref[4]) >= best_d:
                    continue
                if s5_abs < SINGULAR_EPS:
                    t6 = hint[5] if hint is not None else 0.0
                else:
                    t6 = math.atan2(sign5 * (-r01 * s1 + r11 * c1), sign5 * (r00 * s1 - r10 * c1))
                s6, c6 = math.sin(t6), math.cos(t6)
                t6w = _wrap(t6)
                c5e = math.cos(t5)
                # Rows 0, 1 of inv(A1) @ T06, times inv(A5 A6) (closed form, see docstring).
                b00, b01, b02 = c1 * r00 + s1 * r10, c1 * r01 + s1 * r11, c1 * r02 + s1 * r12
                b10, b11, b12 = r20, r21, r22
                cpx, cpy, cpz = d5 * s6, d5 * c6, -d6
                cxx, cxy, cxz = c5e * c6, -c5e * s6, -math.sin(t5)
                p14x = b00 * cpx + b01 * cpy + b02 * cpz + c1 * px + s1 * py
                p14y = b10 * cpx + b11 * cpy + b12 * cpz + pz - d1
                x14x = b00 * cxx + b01 * cxy + b02 * cxz
                x14y = b10 * cxx + b11 * cxy + b12 * cxz
                c3 = (p14x * p14x + p14y * p14y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
                if abs(c3) > 1.0 + 1e-12:
                    elbow_fail = True
                    continue
                t3a = math.acos(max(-1.0, min(1.0, c3)))
                base_angle = math.atan2(p14y, p14x)
                sum234 = math.atan2(x14y, x14x)
                for t3 in ((t3a, -t3a) if t3a > DUPLICATE_TOL else (t3a,)):
                    t2 = base_angle - math.atan2(a3 * math.sin(t3), a2 + a3 * math.cos(t3))
                    t4 = sum234 - t2 - t3
                    # t3 (acos) and t5 (atan2) already lie in [-pi, pi]
                    sol = [t1w, _wrap(t2), t3, _wrap(t4), t5, t6w]
                    if ref is None:
                        sols.append(sol)
                        continue
                    fit = self._fit(sol, ref, best_d)
                    if fit is not None:
                        best, best_d = fit
            if psi < DUPLICATE_TOL:
                break  # both shoulder branches coincide
        if ref is not None:
            return best
        if not sols:
            return SolveOutcome([], UnreachableReason.OUTSIDE_ENVELOPE,
                                'beyond the reach of the elbow' if elbow_fail else 'no solution')
        return SolveOutcome(sols)

    def partial_ik(self, conveyor_T_tcp: FloatArray) -> FloatArray | None:
        """:meth:`_solve12` in numpy for many poses at once: 8 rows per pose; +inf on the rows
        the scalar solver surely finds no solution for (the wrist centre inside the shoulder
        offset cylinder, beyond the elbow's reach, by a margin for round-off), NaN near the
        wrist singularity on the joints the hint fixes. Angles are not wrapped: a row holds
        them up to whole turns."""
        f = self._flanges(conveyor_T_tcp)
        # branches along trailing axes: shoulder (m, 2), wrist (m, 2, 2), elbow (m, 2, 2, 2),
        # so every step is one pass for all 8 rows (row 4 * shoulder + 2 * wrist + elbow)
        r00, r01, r02, px = (f[:, 0, k, None] for k in range(4))
        r10, r11, r12, py = (f[:, 1, k, None] for k in range(4))
        r20, r21, r22, pz = (f[:, 2, k, None, None] for k in range(4))
        d1, a2, a3, d4, d5, d6 = self.d1, self.a2, self.a3, self.d4, self.d5, self.d6
        x5, y5 = px - d6 * r02, py - d6 * r12
        rad5 = np.hypot(x5, y5)[:, 0]
        m = len(f)
        with np.errstate(invalid='ignore', divide='ignore'):
            psi = np.arccos(np.minimum(1.0, d4 / rad5))[:, None]
            phi = np.arctan2(y5, x5) + math.pi / 2
            t1 = phi + psi * _PLUS_MINUS  # (m, 2)
            s1, c1 = np.sin(t1), np.cos(t1)
            c5 = np.clip((px * s1 - py * c1 - d4) / d6, -1.0, 1.0)
            s5_abs = np.hypot(c1 * r02 + s1 * r12, r22[:, :, 0])
            b00, b01, b02 = ((c1 * r00 + s1 * r10)[:, :, None], (c1 * r01 + s1 * r11)[:, :, None],
                             (c1 * r02 + s1 * r12)[:, :, None])
            # the wrist branch flips sin(theta5) and turns theta6 by pi: the functions once
            # per shoulder branch, the other wrist branch by symmetry (atan2 is odd in y)
            t5 = np.arctan2(s5_abs, c5)  # (m, 2)
            c5e, s5e = np.cos(t5)[:, :, None], np.sin(t5)[:, :, None] * _PLUS_MINUS
            t6 = np.arctan2(-r01 * s1 + r11 * c1, r00 * s1 - r10 * c1)
            s6, c6 = np.sin(t6)[:, :, None] * _PLUS_MINUS, np.cos(t6)[:, :, None] * _PLUS_MINUS
            t5, t6 = t5[:, :, None] * _PLUS_MINUS, t6[:, :, None] - _ZERO_PI  # (m, 2, 2)
            cpx, cpy = d5 * s6, d5 * c6
            cxx, cxy = c5e * c6, -c5e * s6
            p14x = b00 * cpx + b01 * cpy - b02 * d6 + (c1 * px)[:, :, None] + \
                (s1 * py)[:, :, None]
            p14y = r20 * cpx + r21 * cpy - r22 * d6 + pz - d1
            x14x = b00 * cxx + b01 * cxy - b02 * s5e
            x14y = r20 * cxx + r21 * cxy - r22 * s5e
            c3 = (p14x * p14x + p14y * p14y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
            t3a = np.arccos(np.clip(c3, -1.0, 1.0))
            base_angle = np.arctan2(p14y, p14x)
            sum234 = np.arctan2(x14y, x14x)
            # the elbow branch flips theta3 and the angle it adds to theta2 (odd in theta3)
            bend = np.arctan2(a3 * np.sin(t3a), a2 + a3 * np.cos(t3a))[..., None] * _PLUS_MINUS
            t3 = t3a[..., None] * _PLUS_MINUS  # (m, 2, 2, 2)
            t2 = base_angle[..., None] - bend
            # joints first in memory (contiguous writes, and the callers' reductions over the
            # joints run over whole blocks); returned as the (m, 8, 6) view of it
            by_joint = np.empty((6, m, 2, 2, 2))
            by_joint[0] = t1[:, :, None, None]
            by_joint[1], by_joint[2] = t2, t3
            by_joint[3] = sum234[..., None] - t2 - t3
            by_joint[4], by_joint[5] = t5[..., None], t6[..., None]
            # near the wrist singularity theta6 is free (the solver takes the hint's) and
            # theta2..4 follow it: unknown; elsewhere, beyond the elbow's reach by more than
            # round-off, the (shoulder, wrist) branch has no solution; and none at all with
            # the wrist centre inside the shoulder offset cylinder
            singular = s5_abs < 1e-6  # (m, 2)
            by_joint[1:4, singular] = math.nan
            by_joint[5, singular] = math.nan
            none = (np.abs(c3) > 1.0 + 1e-6) & ~singular[:, :, None]  # (m, 2, 2)
            none |= (rad5 < d4 - 1e-9)[:, None, None]
            by_joint[:, none] = math.inf
            by_joint[:, np.isnan(rad5)] = math.nan
        return by_joint.reshape(6, m, 8).transpose(1, 2, 0)

    # -- workspace ------------------------------------------------------------------------------
    def workspace_margins(self, conveyor_T_tcp: FloatArray) -> FloatArray | None:
        """:meth:`workspace` in numpy for many poses (m, 4, 4) at once, as the least margin
        over its tests (tilt in rad, heights and distances in m): > 0 inside, < 0 outside,
        NaN for a pose that is not surely a rigid transform (only :meth:`workspace` can
        tell). The same quantities as :meth:`workspace`, so they agree but for round-off."""
        poses = np.asarray(conveyor_T_tcp, dtype=float)
        rigid = surely_rigid(poses)
        rot = poses[:, :3, :3]
        with np.errstate(invalid='ignore', over='ignore'):
            tilt = np.arctan2(np.hypot(rot[:, 0, 2], rot[:, 1, 2]), -rot[:, 2, 2])
            # the wrist centre, base_T_flange's origin less d6 along its z, is one point of
            # the tool frame: a matrix-vector product per pose, not the whole flange
            wx, wy, wz = (self._base_inv[:3] @ (poses @ self._wrist_in_tcp).T)
            dist = np.sqrt(wx * wx + wy * wy + (wz - self.d1) ** 2)
            margin = np.minimum(
                np.minimum(self.max_tilt_rad - tilt, poses[:, 2, 3] - self.z_min_m),
                np.minimum(self.reach_m - dist, np.hypot(wx, wy) - self.d4))
        return np.where(rigid, margin, math.nan)

    def workspace(self, conveyor_T_tcp: FloatArray) -> WorkspaceCheck:
        """Reach sphere about the shoulder, a floor height, and the tool within the tilt cone.

        This is the scheduler's cheap pre-filter (tool pointing down within
        ``max_tool_tilt_rad``); :meth:`ik` itself accepts any orientation.
        """
        pose12 = valid_pose12(conveyor_T_tcp)
        if pose12 is None:
            return WorkspaceCheck(False, UnreachableReason.INVALID_POSE, 'not a rigid transform')
        tilt = tool_tilt(conveyor_T_tcp[:3, :3])
        if tilt > self.max_tilt_rad:
            return WorkspaceCheck(False, UnreachableReason.ORIENTATION_NOT_ALLOWED,
                                  f'tool tilted {tilt:.3f} rad > {self.max_tilt_rad} rad')
        if pose12[11] < self.z_min_m:
            return WorkspaceCheck(False, UnreachableReason.OUTSIDE_ENVELOPE,
                                  f'tcp z {pose12[11]:.3f} m < {self.z_min_m} m')
        # plain floats: the scheduler tests two poses per candidate projection
        f = self._flange12(pose12)
        wx, wy, wz = f[3] - self.d6 * f[2], f[7] - self.d6 * f[6], f[11] - self.d6 * f[10]
        dist = math.sqrt(wx * wx + wy * wy + (wz - self.d1) ** 2)
        if dist > self.reach_m:
            return WorkspaceCheck(False, UnreachableReason.OUTSIDE_ENVELOPE,
                                  f'wrist {dist:.3f} m from the shoulder > reach {self.reach_m} m')
        if math.hypot(wx, wy) < self.d4:
            return WorkspaceCheck(False, UnreachableReason.OUTSIDE_ENVELOPE,
                                  'wrist inside the shoulder offset cylinder')
        return WorkspaceCheck(True)


def _wrap(angle: float) -> float:
    """Angle wrapped into [-pi, pi]."""
    if -math.pi <= angle <= math.pi:
        return angle
    return (angle + math.pi) % (2.0 * math.pi) - math.pi

