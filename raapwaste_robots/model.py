"""The robot-model interface shared by the scheduler and the simulator.

Frames: every pose is a 4x4 homogeneous transform named by its frames. The *conveyor frame*
(``conveyor``) is the world frame of the cell: x along the belt in the direction of travel,
z up, the belt's top surface at z = 0, y = 0 on the belt's centre line. A robot's base pose is
``conveyor_T_base``; the tool frame is the gripper's TCP, z pointing out of the flange, so a
tool that points down at the belt has its z axis along -z of the conveyor frame.

This module imports no rclpy and no physics engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class RobotError(Exception):
    """Base of the errors of the robot models."""


class RobotConfigError(RobotError, ValueError):
    """A robot or gripper description (YAML or URDF) is missing a value or holds a bad one."""


class UnreachableReason(Enum):
    """Why inverse kinematics found no solution."""

    OUTSIDE_ENVELOPE = 'outside_envelope'
    """The tool position lies outside the robot's working envelope or reach."""
    ORIENTATION_NOT_ALLOWED = 'orientation_not_allowed'
    """The robot cannot take this tool orientation (e.g. a delta asked to tilt)."""
    JOINT_LIMITS = 'joint_limits'
    """Solutions exist, but none lies within the joint position limits."""
    SINGULAR = 'singular'
    """The pose lies on a singularity where no isolated solution exists."""
    INVALID_POSE = 'invalid_pose'
    """The pose is not a finite rigid transform (NaN, inf, not orthonormal)."""


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, arrays ordered as ``RobotModel.joint_names``.

    Units: rad (revolute) or m (prismatic); per s, s², s³ for the derivatives.
    """

    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray

    def within(self, q: FloatArray, tol: float = 1e-9) -> bool:
        """True when ``q`` lies within the position limits."""
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


@dataclass(frozen=True)
class IKResult:
    """Every inverse-kinematics solution within limits, or the reason there is none."""

    solutions: tuple[FloatArray, ...]
    reason: UnreachableReason | None = None
    detail: str = ''

    @property
    def reachable(self) -> bool:
        return len(self.solutions) > 0


@dataclass(frozen=True)
class WorkspaceCheck:
    """Answer of the workspace test of a tool pose."""

    inside: bool
    reason: UnreachableReason | None = None
    detail: str = ''


class ShapeKind(Enum):
    """Primitive collision shapes (python-fcl has each)."""

    BOX = 'box'
    """params: (size_x, size_y, size_z) in m, centred on the frame."""
    CYLINDER = 'cylinder'
    """params: (radius, length) in m, axis along the frame's z, centred."""
    CAPSULE = 'capsule'
    """params: (radius, length) in m, axis along z, centred; length excludes the caps."""
    SPHERE = 'sphere'
    """params: (radius,) in m."""


@dataclass(frozen=True)
class CollisionShape:
    """One primitive of a link (or of the cell) at a pose in the conveyor frame."""

    name: str
    kind: ShapeKind
    params: tuple[float, ...]
    conveyor_T_shape: FloatArray


@dataclass(frozen=True)
class JointStateSample:
    """A robot's measured joint state, the one record of it (the sim reports it, the executor
    and the tree read it): positions in rad (or m for prismatic joints), velocities per second,
    ``stamp_s`` on the clock that measured it."""

    names: tuple[str, ...]
    positions: tuple[float, ...]
    velocities: tuple[float, ...] = ()
    stamp_s: float = 0.0

    def position_of(self) -> dict[str, float]:
        return dict(zip(self.names, self.positions, strict=False))


class GripperKind(Enum):
    """The two gripper families, behind one command interface (the one declaration: every
    package imports it from here)."""

    VACUUM = 'vacuum'
    """Suction cup: grasps at the piece's mask centre, yaw free; commanded by a target pressure
    relative to ambient (negative)."""
    FINGER = 'finger'
    """Antipodal parallel gripper: closes along the TCP's x axis, across the piece's shorter
    side; commanded by an opening setpoint."""


@dataclass(frozen=True)
class GripperModel:
    """A gripper, independent of the robot it is mounted on: the one source of its geometry
    (``config/robots/grippers.yaml``) for the grasp generator, the scheduler and the sim.

    ``flange_T_tcp`` is the tool offset from the robot's flange to the TCP. A finger gripper's
    TCP lies between its fingertips; the fingers close along the TCP's x axis, their pads are
    ``pad_width_m`` wide along its y axis and reach ``pad_length_m`` back from the tips (along
    the TCP's -z, i.e. up from the tips when the tool points down).

    Attributes:
        opening_min_m: Narrowest opening (fully closed), m.
        opening_max_m: Widest opening: the stroke, m. A piece wider than the stroke less the
            pre-shape margin is refused at grasp generation.
        close_time_s: A full stroke's closing time (vacuum: build-up to grip pressure), s.
        open_time_s: A full stroke's opening time (vacuum: release), s.
        cup_radius_m: The vacuum cup's radius (0 for fingers).
        pad_width_m: Finger pad width across the closing axis (0 for a cup).
        pad_length_m: Finger pad length from the tip up (0 for a cup).
        preshape_margin_m: The fingers pre-shape to the piece's width plus this (both sides
            together), so they come down around it and close over this distance only.
        tip_clearance_m: Lowest fingertip height above the belt top in a grasp.
        grip_pressure_pa: A vacuum grasp's target pressure relative to ambient, Pa (negative;
            0 for fingers).
    """

    name: str
    kind: GripperKind
    flange_T_tcp: FloatArray
    collision: tuple[CollisionShape, ...]  # poses relative to the TCP frame
    opening_min_m: float
    opening_max_m: float
    close_time_s: float
    open_time_s: float
    cup_radius_m: float = 0.0
    pad_width_m: float = 0.0
    pad_length_m: float = 0.0
    preshape_margin_m: float = 0.0
    tip_clearance_m: float = 0.0
    grip_pressure_pa: float = 0.0

    @property
    def stroke_m(self) -> float:
        """The range of the opening, m."""
        return self.opening_max_m - self.opening_min_m

    def travel_time_s(self, distance_m: float, closing: bool = True) -> float:
        """How long the fingers take to move ``distance_m`` of opening, at the speed of a full
        stroke in ``close_time_s`` (``open_time_s`` when opening). A cup: its close/open time."""
        full_s = self.close_time_s if closing else self.open_time_s
        if self.kind is not GripperKind.FINGER or self.stroke_m <= 0.0:
            return full_s
        return full_s * min(abs(distance_m), self.stroke_m) / self.stroke_m

    @property
    def grasp_close_s(self) -> float:
        """From the pre-shape to contact: the fingers close over the margin; a cup seals."""
        return self.travel_time_s(self.preshape_margin_m)

    @property
    def release_open_s(self) -> float:
        """From holding to letting go: the fingers open by the margin; a cup vents."""
        return self.travel_time_s(self.preshape_margin_m, closing=False)

    @property
    def letting_go_s(self) -> tuple[float, float]:
        """The earliest and the latest time after a release command at which the piece leaves
        the gripper: fingers let go as they part and surely once open by the margin; a cup
        holds until it has vented."""
        if self.kind is GripperKind.FINGER:
            return 0.0, self.release_open_s
        return self.open_time_s, self.open_time_s

    def preshape_opening_m(self, width_m: float) -> float:
        """The opening the fingers pre-shape to for a piece ``width_m`` wide."""
        return width_m + self.preshape_margin_m

    def finger_tip_height_m(self, piece_height_m: float) -> float:
        """The fingertips' (TCP's) height above the belt for a piece ``piece_height_m`` tall
        (unknown: <= 0 or NaN): the pads centred on its mid-height, never lower than
        ``tip_clearance_m`` above the belt."""
        if not (piece_height_m > 0.0 and math.isfinite(piece_height_m)):
            return self.tip_clearance_m
        return max(self.tip_clearance_m, 0.5 * (piece_height_m - self.pad_length_m))


@runtime_checkable
class RobotModel(Protocol):
    """What every robot gives the scheduler and the simulator.

    Implementations keep an immutable description; all methods are pure functions of their
    arguments (no hidden mutable state), so a model may be shared across threads.
    """

    @property
    def name(self) -> str: ...

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    def limits(self) -> JointLimits: ...

    @property
    def conveyor_T_base(self) -> FloatArray: ...

    @property
    def home(self) -> FloatArray:
        """Home joint configuration."""
        ...

    @property
    def place_configurations(self) -> dict[str, FloatArray]:
        """Named joint configurations above each bin, by bin name."""
        ...

    @property
    def gripper(self) -> GripperModel: ...

    def fk(self, q: FloatArray) -> FloatArray:
        """``conveyor_T_tcp`` of joint state ``q``."""
        ...

    def ik(self, conveyor_T_tcp: FloatArray) -> IKResult:
        """Every solution within joint limits, or the reason there is none."""
        ...

    def nearest_ik(self, conveyor_T_tcp: FloatArray, q_ref: FloatArray) -> IKResult:
        """The one solution nearest to ``q_ref`` (weighted joint distance), or the reason."""
        ...

    def workspace(self, conveyor_T_tcp: FloatArray) -> WorkspaceCheck:
        """Cheap test: is the pose inside the envelope, reach and allowed orientations?"""
        ...

    def collision_shapes(self, q: FloatArray) -> tuple[CollisionShape, ...]:
        """The links' (and the mounted gripper's) collision primitives at ``q``."""
        ...


@runtime_checkable
class DisplayableRobot(RobotModel, Protocol):
    """A robot model the simulator can show and drive through its URDF.

    Every model of this package implements it. For a serial robot the URDF's joints are the
    model's joints; a parallel robot (the delta) has an open-chain stand-in URDF, and
    ``stand_in_joint_positions`` maps the model's joint vector onto its joints.
    """

    @property
    def urdf_path(self) -> Path:
        """The URDF file in ``urdf/``."""
        ...

    def stand_in_joint_positions(self, q: FloatArray) -> dict[str, float]:
        """URDF joint positions, by joint name, that display joint state ``q``."""
        ...


@dataclass(frozen=True)
class CameraDescription:
    """Placeholder for the simulator's camera: pose, field of view, resolution.

    ``conveyor_T_camera``: optical frame (z along the view axis, x right, y down in the image).
    """

    conveyor_T_camera: FloatArray
    horizontal_fov_rad: float
    width_px: int = 640
    height_px: int = 480


@dataclass(frozen=True)
class CellDescription:
    """Static cell geometry in the conveyor frame, loaded from config.

    ``bins`` maps a bin name to ``conveyor_T_bin`` (the centre of the bin's rim, z up);
    ``static`` holds every fixed collision primitive: the belt (shape ``belt``, top face at
    z = 0), each bin as floor and walls (``bin_x#floor``, ``bin_x#wall_x_min``, ...) and the
    cell's frames. A robot's own stand comes with the robot (its YAML), not the cell.
    """

    belt_length_m: float
    belt_width_m: float
    belt_speed_mps: float
    bins: dict[str, FloatArray] = field(default_factory=dict)  # bin name -> conveyor_T_bin
    static: tuple[CollisionShape, ...] = ()
    belt_x_min_m: float = -5.0
    """Upstream end of the belt; it runs to ``belt_x_min_m + belt_length_m``."""
    belt_thickness_m: float = 0.05
    material_bins: dict[str, str] = field(default_factory=dict)
    """Material class name (``stone``, ``wood``, ``plastic``) -> bin name."""
    bin_sizes_m: dict[str, FloatArray] = field(default_factory=dict)
    """Bin name -> outer size (x, y, depth) in m."""
    camera: CameraDescription | None = None
    bin_walls_m: dict[str, float] = field(default_factory=dict)
    """Bin name -> wall thickness in m (the opening is the size less two walls)."""
    name: str = 'shared'
    """The cell's name (its file stem in ``config/cells/``)."""

    def bin_opening_m(self, name: str) -> FloatArray:
        """The inner size (x, y) of bin ``name``'s opening: its outer size less two walls."""
        return self.bin_sizes_m[name][:2] - 2 * self.bin_walls_m.get(name, 0.0)
