"""A small fake robot and collision world conforming to the ``raapwaste_robots`` protocol.

For tests and benchmarks that must not depend on the real robot models: a 4-axis Cartesian
gantry (x, y, z, yaw of a downward tool) whose joints are the TCP coordinates in the conveyor
frame, and a collision world of axis-aligned boxes tested against a sphere at the TCP.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from raapwaste_robots.model import (
    CollisionShape,
    GripperKind,
    GripperModel,
    IKResult,
    JointLimits,
    ShapeKind,
    UnreachableReason,
    WorkspaceCheck,
)
from raapwaste_scheduler.records import FloatArray, top_down_pose

FAKE_GRIPPER = GripperModel(name='fake_vacuum', kind=GripperKind.VACUUM, flange_T_tcp=np.eye(4),
                            collision=(), opening_min_m=0.0, opening_max_m=0.1,
                            close_time_s=0.1, open_time_s=0.05, cup_radius_m=0.02)


def _limits() -> JointLimits:
    return JointLimits(lower=np.array([-0.6, -0.3, 0.0, -math.pi]),
                       upper=np.array([0.6, 0.8, 0.6, math.pi]),
                       velocity=np.array([2.0, 2.0, 2.0, 6.0]),
                       acceleration=np.array([10.0, 10.0, 10.0, 30.0]),
                       jerk=np.array([400.0, 400.0, 400.0, 1200.0]))


@dataclass(frozen=True, eq=False)
class FakeGantry:
    """x, y, z (m) and yaw (rad) of a tool pointing down; the joints are the TCP pose."""

    limits: JointLimits = field(default_factory=_limits)
    place_configurations: dict[str, FloatArray] = field(default_factory=lambda: {
        'bin_stone': np.array([0.0, 0.65, 0.35, 0.0]),
        'bin_wood': np.array([0.35, 0.65, 0.35, 0.0]),
        'bin_plastic': np.array([-0.35, 0.65, 0.35, 0.0])})
    name: str = 'fake_gantry'
    joint_names: tuple[str, ...] = ('x', 'y', 'z', 'yaw')
    conveyor_T_base: FloatArray = field(default_factory=lambda: np.eye(4))
    home: FloatArray = field(default_factory=lambda: np.array([0.0, 0.3, 0.35, 0.0]))
    gripper: GripperModel = FAKE_GRIPPER

    def fk(self, q: FloatArray) -> FloatArray:
        return top_down_pose(float(q[0]), float(q[1]), float(q[2]), float(q[3]))

    def workspace(self, conveyor_T_tcp: FloatArray) -> WorkspaceCheck:
        pose = np.asarray(conveyor_T_tcp)
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
            return WorkspaceCheck(False, UnreachableReason.INVALID_POSE)
        if pose[2, 2] > -0.999:
            return WorkspaceCheck(False, UnreachableReason.ORIENTATION_NOT_ALLOWED)
        p = pose[:3, 3]
        if np.any(p < self.limits.lower[:3]) or np.any(p > self.limits.upper[:3]):
            return WorkspaceCheck(False, UnreachableReason.OUTSIDE_ENVELOPE)
        return WorkspaceCheck(True)

    def ik(self, conveyor_T_tcp: FloatArray) -> IKResult:
        check = self.workspace(conveyor_T_tcp)
        if not check.inside:
            return IKResult((), check.reason, check.detail)
        pose = np.asarray(conveyor_T_tcp)
        yaw = math.atan2(pose[1, 0], pose[0, 0])
        return IKResult((np.array([pose[0, 3], pose[1, 3], pose[2, 3], yaw]),))

    def nearest_ik(self, conveyor_T_tcp: FloatArray, q_ref: FloatArray) -> IKResult:
        result = self.ik(conveyor_T_tcp)
        if not result.reachable:
            return result
        q = result.solutions[0].copy()
        # the yaw is periodic: take the turn nearest the reference that stays within limits
        for turn in (-2.0 * math.pi, 2.0 * math.pi):
            alt = q[3] + turn
            if self.limits.lower[3] <= alt <= self.limits.upper[3] and \
                    abs(alt - q_ref[3]) < abs(q[3] - q_ref[3]):
                q[3] = alt
        return IKResult((q,))

    def collision_shapes(self, q: FloatArray) -> tuple[CollisionShape, ...]:
        return (CollisionShape('tool', ShapeKind.SPHERE, (0.01,), self.fk(q)),)


@dataclass(frozen=True)
class FakeCollisionWorld:
    """Axis-aligned boxes ``(low xyz, high xyz)`` and the belt (z < 0) against a TCP sphere."""

    boxes: Sequence[tuple[tuple[float, float, float], tuple[float, float, float]]] = ()
    radius_m: float = 0.01

    def is_free(self, q: FloatArray, allowed: Sequence[tuple[str, str]] = ()) -> bool:
        """The TCP sphere touches no box; ``allowed`` ('gripper', 'belt') lets it touch z=0."""
        p = np.asarray(q[:3], dtype=float)
        if p[2] - self.radius_m < 0.0 and ('gripper', 'belt') not in allowed:
            return False
        r = self.radius_m
        return not any(all(lo[i] - r < p[i] < hi[i] + r for i in range(3))
                       for lo, hi in self.boxes)
