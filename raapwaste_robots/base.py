"""Shared implementation of :class:`~raapwaste_robots.model.RobotModel`.

A concrete robot (UR5e, delta, gantry, ...) subclasses :class:`BaseRobotModel` and supplies
four things: the forward kinematics of its flange in its base frame, the analytic inverse
kinematics of the flange (all principal solutions, no limit filtering), its workspace test and,
optionally, how its URDF stand-in is driven. Everything else (frames, the gripper's tool
offset, joint-limit filtering with 2*pi wrapping, the nearest solution, collision shapes from
the URDF) lives here once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from raapwaste_robots.config import Section
from raapwaste_robots.model import (
    CollisionShape,
    FloatArray,
    GripperModel,
    IKResult,
    JointLimits,
    UnreachableReason,
    WorkspaceCheck,
)
from raapwaste_robots.transforms import (
    ORTHONORMAL_TOL,
    Affine12,
    compose12,
    from_affine12,
    inverse,
    to_affine12,
    valid_pose12,
)
from raapwaste_robots.urdf import UrdfChain, UrdfShape

TWO_PI = 2.0 * math.pi

Solutions = list[list[float]]
"""Raw inverse-kinematics solutions in plain floats, joint order of the model."""


@dataclass(frozen=True)
class SolveOutcome:
    """What a robot's analytic solver found for a flange pose in its base frame."""

    solutions: Solutions
    reason: UnreachableReason | None = None
    detail: str = ''


@dataclass(frozen=True)
class RobotSpec:
    """Everything the loader read for one robot, handed to its model class."""

    name: str
    joint_names: tuple[str, ...]
    limits: JointLimits
    conveyor_T_base: FloatArray
    home: FloatArray
    place_configurations: dict[str, FloatArray]
    gripper: GripperModel
    urdf: UrdfChain
    flange_link: str
    """The URDF link whose frame is the model's flange (the tool offset starts there)."""
    joint_weights: FloatArray
    kinematics: Section
    """The robot-specific ``kinematics`` section (DH, arm lengths, ...)."""
    workspace: Section
    """The robot-specific ``workspace`` section (reach, envelope, tilt tolerance)."""
    stand: tuple[CollisionShape, ...] = ()
    """The robot's static stand / frame, in the conveyor frame."""
    ignore_pairs: frozenset[frozenset[str]] = field(default_factory=frozenset)
    """Body pairs never checked (e.g. the first link resting on its pedestal)."""


class BaseRobotModel:
    """Common part of every robot model; see the module docstring for what subclasses add."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self._base = spec.conveyor_T_base
        self._base_inv = inverse(spec.conveyor_T_base)
        self._tcp = spec.gripper.flange_T_tcp
        self._tcp_inv = inverse(spec.gripper.flange_T_tcp)
        self._lower = spec.limits.lower.tolist()
        self._upper = spec.limits.upper.tolist()
        self._weights = spec.joint_weights.tolist()
        # Limits widened by 1e-9 (as JointLimits.within) so a solution on a limit is kept.
        self._lower_tol = [v - 1e-9 for v in self._lower]
        self._upper_tol = [v + 1e-9 for v in self._upper]
        # Joints whose range spans more than 2*pi get the k*2*pi variant nearest to a reference.
        self._wraps = [kind in ('revolute', 'continuous') for kind in self._joint_kinds()]
        self._joint_rows = tuple(zip(self._lower_tol, self._upper_tol, self._wraps,
                                     self._weights))
        named = _unique_names(spec.urdf.shapes)
        self._base12 = to_affine12(self._base)
        self._tcp12 = to_affine12(self._tcp)
        self._base_inv12 = to_affine12(self._base_inv)
        self._tcp_inv12 = to_affine12(self._tcp_inv)
        self._shape_table = [(s.link, to_affine12(s.link_T_shape)) for _, s in named]
        self._gripper_table = [to_affine12(s.conveyor_T_shape) for s in spec.gripper.collision]
        self._shape_meta = [(name, s.kind, s.params) for name, s in named] + [
            (s.name, s.kind, s.params) for s in spec.gripper.collision]
        # the batch form of the tables: link per shape, link_T_shape stacked, tcp_T_shape
        self._shape_links = [s.link for _, s in named]
        self._link_T_shapes = np.array([s.link_T_shape for _, s in named]).reshape(-1, 4, 4)
        self._tcp_T_gripper = np.array([s.conveyor_T_shape for s in spec.gripper.collision]
                                       ).reshape(-1, 4, 4)

    # -- the RobotModel properties -------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.spec.joint_names

    @property
    def limits(self) -> JointLimits:
        return self.spec.limits

    @property
    def conveyor_T_base(self) -> FloatArray:
        return self.spec.conveyor_T_base

    @property
    def home(self) -> FloatArray:
        return self.spec.home

    @property
    def place_configurations(self) -> dict[str, FloatArray]:
        return self.spec.place_configurations

    @property
    def gripper(self) -> GripperModel:
        return self.spec.gripper

    @property
    def urdf_path(self) -> Path:
        return self.spec.urdf.path

    # -- what subclasses implement ------------------------------------------------------------
    def _joint_kinds(self) -> list[str]:
        """'revolute' or 'prismatic' per model joint, from the URDF when the names match."""
        kinds = {j.name: j.kind for j in self.spec.urdf.joints}
        return [kinds.get(name, 'revolute') for name in self.spec.joint_names]

    def flange_in_base(self, q: Sequence[float] | FloatArray) -> FloatArray:
        """``base_T_flange`` at joint state ``q``."""
        raise NotImplementedError

    def solve_flange(self, base_T_flange: FloatArray, hint: Sequence[float] | None
                     ) -> SolveOutcome:
        """All principal IK solutions of ``base_T_flange`` (no limit filtering).

        ``hint`` (a joint state, or None) picks the free joint at a singularity.
        """
        raise NotImplementedError

    def workspace(self, conveyor_T_tcp: FloatArray) -> WorkspaceCheck:
        """Cheap test of the envelope, reach and allowed tool orientations."""
        raise NotImplementedError

    def partial_ik(self, conveyor_T_tcp: FloatArray) -> FloatArray | None:
        """Optional, for cheap bounds: the joints a robot fixes in closed form for many tool
        poses (shape (m, 4, 4)) without solving the whole IK.

        Returns:
            Rows of shape (m, b, dof) such that every IK solution of pose i within limits
            agrees, up to whole turns of its joints, with some row ``[i, r]`` on that row's
            finite entries (NaN: not fixed) and with no row that is +inf throughout (a
            branch surely without a solution); or None when the robot offers none (this
            default). Solutions that do not exist need no row: a row promises nothing.
        """
        return None

    def workspace_margins(self, conveyor_T_tcp: FloatArray) -> FloatArray | None:
        """Optional, for cheap filtering: :meth:`workspace` of many tool poses (m, 4, 4) at
        once, as a signed margin per pose (> 0 inside, < 0 outside, both but for round-off;
        NaN: only :meth:`workspace` can tell); or None when the robot offers none (this
        default)."""
        return None

    def _flanges(self, conveyor_T_tcp: FloatArray) -> FloatArray:
        """``base_T_flange`` of many tool poses (m, 4, 4) at once."""
        return self._base_inv @ np.asarray(conveyor_T_tcp, dtype=float) @ self._tcp_inv

    def stand_in_joint_positions(self, q: Sequence[float] | FloatArray) -> dict[str, float]:
        """Positions of the URDF's joints, by name, that display joint state ``q``.

        For a serial robot the URDF joints are the model's joints; a parallel robot
        (the delta) maps its joint vector onto its open-chain stand-in.
        """
        values = q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]
        return dict(zip(self.spec.joint_names, values))

    # -- kinematics ---------------------------------------------------------------------------
    def fk(self, q: FloatArray) -> FloatArray:
        """``conveyor_T_tcp`` of joint state ``q``."""
        return self._base @ self.flange_in_base(q) @ self._tcp

    def ik(self, conveyor_T_tcp: FloatArray) -> IKResult:
        """Every solution within joint limits, or the reason there is none."""
        return self._ik(conveyor_T_tcp, None)

    def nearest_ik(self, conveyor_T_tcp: FloatArray, q_ref: FloatArray) -> IKResult:
        """The solution nearest to ``q_ref`` (weighted, with 2*pi wrapping), or the reason."""
        try:
            ref = [float(v) for v in q_ref]
        except (TypeError, ValueError):
            return IKResult((), UnreachableReason.INVALID_POSE, 'q_ref is not a joint vector')
        if len(ref) != len(self._lower) or not all(math.isfinite(v) for v in ref):
            return IKResult((), UnreachableReason.INVALID_POSE,
                            f'q_ref must be {len(self._lower)} finite values')
        return self._ik(conveyor_T_tcp, ref)

    def nearest_ik_path(self, poses: Sequence[FloatArray], q_ref: FloatArray,
                        max_step_rad: float, first_known: bool = False) -> FloatArray | str:
        """Joint samples following ``poses``, each the :meth:`nearest_ik` solution of its pose
        from the previous sample (from ``q_ref`` for the first; ``q_ref`` itself when
        ``first_known``), or the reason: a pose without a solution, or a step of more than
        ``max_step_rad`` on a joint (a branch change). The scheduler's Cartesian paths: the
        same answers as :meth:`nearest_ik` per sample, without its per-call conversions."""
        count = len(poses)
        try:
            ref = [float(v) for v in q_ref]
        except (TypeError, ValueError):
            ref = []
        rows: list[list[float]] = []
        if len(ref) != len(self._lower) or not all(math.isfinite(v) for v in ref):
            return self._path_failure(poses, 0, q_ref)
        for i, pose in enumerate(poses):
            if first_known and i == 0:
                rows.append(ref)
                continue
            pose12 = valid_pose12(pose)
            best = None if pose12 is None else self._nearest12(self._flange12(pose12), ref)
            if best is None:
                return self._path_failure(poses, i, np.array(ref))
            if i > 0:
                step = max(abs(a - b) for a, b in zip(best, ref))
                if step > max_step_rad:
                    return f'IK jumps {step:.2f} at sample {i}'
            rows.append(best)
            ref = best
        return np.array(rows).reshape(count, len(self._lower))

    def _path_failure(self, poses: Sequence[FloatArray], i: int, q_ref: FloatArray) -> str:
        result = self.nearest_ik(poses[i], q_ref)
        why = result.reason.value if result.reason else 'unreachable'
        return f'no IK at sample {i}/{len(poses)}: {why} {result.detail}'.rstrip()

    def _flange12(self, conveyor_T_tcp12: Affine12) -> Affine12:
        """``base_T_flange`` of a tool pose, both in the 12-float format (hot path)."""
        return compose12(compose12(self._base_inv12, conveyor_T_tcp12), self._tcp_inv12)

    def _solve12(self, base_T_flange12: Affine12, hint: Sequence[float] | None
                 ) -> SolveOutcome:
        """:meth:`solve_flange` of a flange pose in the 12-float format; robots with a
        plain-float solver override this to skip the array round trip."""
        return self.solve_flange(from_affine12(base_T_flange12), hint)

    def _ik(self, conveyor_T_tcp: FloatArray, ref: list[float] | None) -> IKResult:
        pose12 = valid_pose12(conveyor_T_tcp)
        if pose12 is None:
            return IKResult((), UnreachableReason.INVALID_POSE,
                            'pose is not a finite 4x4 rigid transform')
        flange12 = self._flange12(pose12)
        if ref is not None:
            best = self._nearest12(flange12, ref)
            if best is not None:
                return IKResult((np.array(best),))
        outcome = self._solve12(flange12, ref)  # (with a reference: only to say why not)
        if not outcome.solutions:
            return IKResult((), outcome.reason or UnreachableReason.OUTSIDE_ENVELOPE,
                            outcome.detail)
        if ref is not None:
            kept = []
        else:
            # Near itself: each solution only moved into the limits by whole turns.
            kept = [fit[0] for s in outcome.solutions
                    if (fit := self._fit(s, s, math.inf)) is not None]
        if not kept:
            return IKResult((), UnreachableReason.JOINT_LIMITS,
                            f'{len(outcome.solutions)} solutions, none within the joint limits')
        return IKResult(tuple(np.array(s) for s in kept))

    def _nearest12(self, base_T_flange12: Affine12, ref: list[float]) -> list[float] | None:
        """The :meth:`nearest_ik` solution of a flange pose (12-float format), or None;
        robots whose solver can skip branches that cannot be nearer override this."""
        outcome = self._solve12(base_T_flange12, ref)
        return self._nearest_within_limits(outcome.solutions, ref) if outcome.solutions \
            else None

    def _nearest_within_limits(self, solutions: Solutions, ref: list[float]
                               ) -> list[float] | None:
        """The solution (moved into the limits by whole turns, :meth:`_fit`) with the least
        :meth:`_distance` to ``ref``, the first of equals; None if none fits the limits.

        The same result as filtering then ``min``, fused into one pass that drops a solution
        as soon as its partial distance reaches the best one's: this runs for every sample of
        every Cartesian path the scheduler solves."""
        best: list[float] | None = None
        best_d = math.inf
        for sol in solutions:
            fit = self._fit(sol, ref, best_d)
            if fit is not None:
                best, best_d = fit
        return best

    def _fit(self, sol: list[float], ref: list[float], best_d: float
             ) -> tuple[list[float], float] | None:
        """``sol`` moved into the limits near ``ref`` and its :meth:`_distance`, or None when
        it does not fit the limits or is not nearer than ``best_d``."""
        out = []
        d = 0.0
        for value, r, (lo, hi, wrap, w) in zip(sol, ref, self._joint_rows):
            if wrap:
                value += TWO_PI * round((r - value) / TWO_PI)
            if value < lo or value > hi:
                if not wrap:
                    return None
                value += TWO_PI if value < lo else -TWO_PI
                if value < lo or value > hi:
                    return None
            d += w * (value - r) ** 2
            if d >= best_d:  # partial sums only grow: this one cannot be nearer
                return None
            out.append(value)
        return out, d

    def _joint_term(self, k: int, value: float, r: float) -> float:
        """A lower bound of joint ``k``'s term in :meth:`_fit`'s distance of any solution
        with that joint value (its whole-turn variants included, a nanoradian less for
        round-off): lets a solver skip a branch of solutions that cannot be nearer."""
        _, _, wrap, w = self._joint_rows[k]
        d = value - r
        if wrap:
            d = (d + math.pi) % TWO_PI - math.pi
        d = abs(d) - 1e-9
        return w * d * d if d > 0.0 else 0.0

    def _distance(self, sol: list[float], ref: list[float]) -> float:
        return sum(w * (a - b) ** 2 for w, a, b in zip(self._weights, sol, ref))

    # -- collision ----------------------------------------------------------------------------
    def collision_poses12(self, q: Sequence[float] | FloatArray) -> list[Affine12]:
        """``conveyor_T_shape`` of every collision shape at ``q`` (hot path, 12-float format).

        Same order and count as :meth:`collision_shapes` for every ``q``: the URDF's shapes,
        then the gripper's.
        """
        links = self.spec.urdf.link_poses12(self._base12, self.stand_in_joint_positions(q))
        out = [compose12(links[link], link_T_shape) for link, link_T_shape in self._shape_table]
        conveyor_T_tcp = compose12(links[self.spec.flange_link], self._tcp12)
        out += [compose12(conveyor_T_tcp, tcp_T_shape) for tcp_T_shape in self._gripper_table]
        return out

    def collision_poses_many(self, qs: FloatArray) -> FloatArray | None:
        """:meth:`collision_poses12` of many joint states (n, dof) at once, as an
        (n, shapes, 3, 4) array; None for a robot whose URDF stand-in is not driven by its
        joints directly (it overrides :meth:`stand_in_joint_positions`): ask per state."""
        if type(self).stand_in_joint_positions is not BaseRobotModel.stand_in_joint_positions \
                or type(self).collision_poses12 is not BaseRobotModel.collision_poses12:
            return None
        qs = np.asarray(qs, dtype=float)
        count = len(qs)
        links = self.spec.urdf.link_poses_many(
            self._base, {name: qs[:, i] for i, name in enumerate(self.spec.joint_names)}, count)
        out = np.empty((count, len(self._shape_links) + len(self._tcp_T_gripper), 3, 4))
        for k, (link, link_T_shape) in enumerate(zip(self._shape_links, self._link_T_shapes)):
            out[:, k] = (links[link] @ link_T_shape)[:, :3]
        if len(self._tcp_T_gripper):
            conveyor_T_tcp = links[self.spec.flange_link] @ self._tcp
            out[:, len(self._shape_links):] = (conveyor_T_tcp[:, None] @
                                               self._tcp_T_gripper[None])[:, :, :3]
        return out

    def collision_shapes(self, q: FloatArray) -> tuple[CollisionShape, ...]:
        """The URDF links' collision primitives and the gripper's, in the conveyor frame."""
        return tuple(CollisionShape(name, kind, params, from_affine12(pose))
                     for (name, kind, params), pose in zip(self._shape_meta,
                                                           self.collision_poses12(q)))


def surely_rigid(poses: FloatArray) -> NDArray[np.bool_]:
    """Which of many poses (m, 4, 4) :func:`~raapwaste_robots.transforms.valid_pose12` surely
    accepts (finite, orthonormal, det +1, last row 0 0 0 1 within half its tolerance): the
    vectorised helpers leave the others to the scalar tests."""
    tol = 0.5 * ORTHONORMAL_TOL
    # columns as rows of 3 x m (a stacked 3x3 matmul costs ~1 us per pose)
    x, y, z = np.ascontiguousarray(poses[:, :3, :3].transpose(2, 1, 0))
    with np.errstate(invalid='ignore'):
        worst = np.abs(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] - 1.0)
        for a, b, unit in ((y, y, 1.0), (z, z, 1.0), (x, y, 0.0), (x, z, 0.0), (y, z, 0.0)):
            worst = np.fmax(worst, np.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] - unit))
        det = (x[1] * y[2] - x[2] * y[1]) * z[0] + (x[2] * y[0] - x[0] * y[2]) * z[1] + \
            (x[0] * y[1] - x[1] * y[0]) * z[2]
        last = poses[:, 3]  # 0 0 0 1 (each alone: a float max over 4 entries is slow)
        return (worst < tol) & (np.abs(det - 1.0) < tol) & (np.abs(last[:, 0]) < tol) & \
            (np.abs(last[:, 1]) < tol) & (np.abs(last[:, 2]) < tol) & \
            (np.abs(last[:, 3] - 1.0) < tol)  # NaN: False


def _unique_names(shapes: Sequence[UrdfShape]) -> list[tuple[str, UrdfShape]]:
    """Name shapes by link, ``link#1``, ``link#2`` for a link's second and later shapes."""
    seen: dict[str, int] = {}
    out = []
    for shape in shapes:
        link = shape.link
        count = seen.get(link, 0)
        seen[link] = count + 1
        out.append((f'{link}#{count}' if count else link, shape))
    return out


def body_of(shape_name: str) -> str:
    """The body (link, bin, belt, ...) a shape belongs to: its name before any ``#``."""
    return shape_name.split('#', 1)[0]
