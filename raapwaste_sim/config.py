"""Frozen, validated configuration records of the simulated cell.

Every record validates itself in ``__post_init__`` and raises :class:`SimConfigError` (a
``ValueError``) naming the parameter and its allowed range. Units are SI and said in the names.
The node reads its ROS parameters (config/sim.yaml) into these records; tests build them directly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from raapwaste_robots.materials import SORTED_MATERIALS, Material
from raapwaste_robots.model import CellDescription
from raapwaste_sim.errors import SimConfigError


def check_range(name: str, value: float, low: float, high: float = math.inf) -> None:
    """Raise :class:`SimConfigError` unless ``low <= value <= high`` (and ``value`` is finite).

    Args:
        name: Parameter name quoted in the message.
        value: Value to check.
        low: Smallest allowed value.
        high: Largest allowed value (``inf``: unbounded).
    """
    if not isinstance(value, (int, float)) or math.isnan(value) or not low <= value <= high:
        raise SimConfigError(f'{name} = {value!r} is outside the allowed range [{low}, {high}]')


@dataclass(frozen=True)
class BeltConfig:
    """The conveyor: a kinematic belt made of slats moving at ``speed_mps`` along +x.

    The belt's top surface is at z = 0 and spans x in [start_x_m, start_x_m + length_m],
    y in [-width_m / 2, width_m / 2].
    """

    length_m: float = 10.0
    width_m: float = 0.6
    speed_mps: float = 0.35
    start_x_m: float = -5.0
    friction: float = 0.8
    slat_length_m: float = 0.5
    floor_z_m: float = -0.8

    def __post_init__(self) -> None:
        check_range('belt.length_m', self.length_m, 0.5, 1000.0)
        check_range('belt.width_m', self.width_m, 0.1, 5.0)
        check_range('belt.speed_mps', self.speed_mps, 0.0, 5.0)
        check_range('belt.start_x_m', self.start_x_m, -1000.0, 1000.0)
        check_range('belt.friction', self.friction, 0.0, 5.0)
        check_range('belt.slat_length_m', self.slat_length_m, 0.05, self.length_m)
        check_range('belt.floor_z_m', self.floor_z_m, -10.0, -0.05)

    @property
    def end_x_m(self) -> float:
        return self.start_x_m + self.length_m


def _default_material_probs() -> Mapping[Material, float]:
    return MappingProxyType({m: 1.0 / 3.0 for m in SORTED_MATERIALS})


SHAPE_BANK_MAX = 100_000
"""Most distinct piece shapes a trial may have (each holds ~20 kB in the physics engine)."""


@dataclass(frozen=True)
class SpawnConfig:
    """Object arrivals: a Poisson process with placement rate PR, normal lateral position.

    Past its first ``shape_bank_size`` pieces, a trial's pieces reuse their shapes: pybullet
    frees neither the shapes nor the bodies it made, so a shape per piece would grow the sim
    by ~20 kB a piece for as long as the trial runs.
    """

    rate_per_min: float = 20.0
    spawn_x_m: float = -2.0
    lateral_mean_m: float = 0.0
    lateral_sigma_m: float = 0.08
    lateral_limit_m: float = 0.22
    drop_height_m: float = 0.01
    size_min_m: float = 0.025
    size_max_m: float = 0.15
    grippable_max_m: float = 0.08
    material_probs: Mapping[Material, float] = field(default_factory=_default_material_probs)
    max_spawn_delay_s: float = 5.0
    shape_bank_size: int = 256

    def __post_init__(self) -> None:
        check_range('spawn.rate_per_min', self.rate_per_min, 0.0, 600.0)
        check_range('spawn.spawn_x_m', self.spawn_x_m, -1000.0, 1000.0)
        check_range('spawn.lateral_sigma_m', self.lateral_sigma_m, 0.0, 5.0)
        check_range('spawn.lateral_limit_m', self.lateral_limit_m, 0.0, 5.0)
        check_range('spawn.lateral_mean_m', self.lateral_mean_m,
                    -self.lateral_limit_m, self.lateral_limit_m)
        check_range('spawn.drop_height_m', self.drop_height_m, 0.0, 1.0)
        check_range('spawn.size_min_m', self.size_min_m, 0.005, 1.0)
        check_range('spawn.size_max_m', self.size_max_m, self.size_min_m, 1.0)
        check_range('spawn.grippable_max_m', self.grippable_max_m, 0.005, 1.0)
        check_range('spawn.max_spawn_delay_s', self.max_spawn_delay_s, 0.0, 600.0)
        check_range('spawn.shape_bank_size', self.shape_bank_size, 1, SHAPE_BANK_MAX)
        if not self.material_probs:
            raise SimConfigError('spawn.material_probs is empty; give at least one material')
        for material, prob in self.material_probs.items():
            if material not in SORTED_MATERIALS:
                raise SimConfigError(f'spawn.material_probs key {material!r} is not a sorted '
                                     'Material')
            check_range(f'spawn.material_probs[{material.value}]', prob, 0.0, 1.0)
        if sum(self.material_probs.values()) <= 0.0:
            raise SimConfigError('spawn.material_probs sum to 0; at least one must be > 0')


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole camera above the belt.

    The pose is the optical frame's (z along the view axis, x right and y down in the image)
    in the conveyor frame, as extrinsic roll-pitch-yaw about fixed x, y, z. The default,
    rpy = (pi, 0, -pi/2), looks straight down with image-top = +x (downstream) and
    image-right = -y, so objects travel up the image; its field of view is 40 deg vertical at
    640x480 (raapwaste_perception's defaults describe exactly this camera). The cells'
    placeholder camera (rpy (pi, 0, pi/2), objects travelling down) is available through
    :func:`camera_config_from_cell`.
    """

    x_m: float = -1.2
    y_m: float = 0.0
    z_m: float = 1.0
    roll_rad: float = math.pi
    pitch_rad: float = 0.0
    yaw_rad: float = -math.pi / 2.0
    width_px: int = 640
    height_px: int = 480
    horizontal_fov_rad: float = 2.0 * math.atan(640.0 / 480.0 * math.tan(math.radians(20.0)))
    near_m: float = 0.05
    far_m: float = 3.0
    rate_hz: float = 5.0

    def __post_init__(self) -> None:
        check_range('camera.z_m', self.z_m, 0.1, 10.0)
        for name in ('roll_rad', 'pitch_rad', 'yaw_rad'):
            check_range(f'camera.{name}', getattr(self, name), -2 * math.pi, 2 * math.pi)
        check_range('camera.width_px', self.width_px, 8, 4096)
        check_range('camera.height_px', self.height_px, 8, 4096)
        check_range('camera.horizontal_fov_rad', self.horizontal_fov_rad, 0.02, 3.0)
        check_range('camera.near_m', self.near_m, 1e-3, self.z_m)
        check_range('camera.far_m', self.far_m, self.z_m, 100.0)
        check_range('camera.rate_hz', self.rate_hz, 0.0, 100.0)


@dataclass(frozen=True)
class GripperSimConfig:
    """The attach rules' tolerances (the paper's geometric constraints). The gripper's own
    geometry (stroke, pads, actuation times) is its model's, ``config/robots/grippers.yaml``."""

    contact_margin_m: float = 0.006
    vacuum_centre_tolerance_m: float = 0.02
    vacuum_on_below_pa: float = -10_000.0
    vacuum_tilt_tolerance_deg: float = 30.0
    approach_radius_m: float = 0.1
    attach_max_force_n: float = 500.0

    def __post_init__(self) -> None:
        check_range('gripper.contact_margin_m', self.contact_margin_m, 1e-4, 0.1)
        check_range('gripper.vacuum_centre_tolerance_m', self.vacuum_centre_tolerance_m, 0.0, 0.2)
        check_range('gripper.vacuum_on_below_pa', self.vacuum_on_below_pa, -100_000.0, 0.0)
        check_range('gripper.vacuum_tilt_tolerance_deg', self.vacuum_tilt_tolerance_deg, 0.0, 90.0)
        check_range('gripper.approach_radius_m', self.approach_radius_m, 0.0, 1.0)
        check_range('gripper.attach_max_force_n', self.attach_max_force_n, 1.0, 1e6)


@dataclass(frozen=True)
class BinConfig:
    """Default bin geometry for bins the cell gives a pose but no size (frame: rim centre)."""

    size_x_m: float = 0.3
    size_y_m: float = 0.3
    depth_m: float = 0.4
    wall_m: float = 0.01

    def __post_init__(self) -> None:
        check_range('bins.size_x_m', self.size_x_m, 0.05, 5.0)
        check_range('bins.size_y_m', self.size_y_m, 0.05, 5.0)
        check_range('bins.depth_m', self.depth_m, 0.01, 2.0)
        check_range('bins.wall_m', self.wall_m, 0.001, min(self.size_x_m, self.size_y_m) / 4)


@dataclass(frozen=True)
class DriveConfig:
    """How the simulated joint drives follow the controller's command.

    Each joint is a servo with velocity feed-forward: it moves at the commanded velocity plus
    the position error over ``servo_lag_s``, within its velocity and acceleration limits. A
    plan within the limits is followed to within a few microradians; one beyond them (a jump,
    a speed the motor does not have) falls behind and shows the tracking error it would show
    on the arm. The limits are the robot model's times a factor: the model's velocity limits
    are the data sheet's, its acceleration limits the planner's choice, kept below what the
    drives can give (config/robots/*.yaml).
    """

    servo_lag_s: float = 0.01
    """Time constant of the position loop, s; 0 = the joints are set to the command exactly."""
    velocity_limit_factor: float = 1.0
    acceleration_limit_factor: float = 3.0

    def __post_init__(self) -> None:
        check_range('drive.servo_lag_s', self.servo_lag_s, 0.0, 1.0)
        check_range('drive.velocity_limit_factor', self.velocity_limit_factor, 0.1, 100.0)
        check_range('drive.acceleration_limit_factor', self.acceleration_limit_factor, 0.1,
                    1000.0)


@dataclass(frozen=True)
class SimConfig:
    """Everything the world needs besides the robot and the cell geometry."""

    time_step_s: float = 1.0 / 240.0
    gravity_mps2: float = 9.81
    belt: BeltConfig = field(default_factory=BeltConfig)
    spawn: SpawnConfig = field(default_factory=SpawnConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    gripper: GripperSimConfig = field(default_factory=GripperSimConfig)
    bins: BinConfig = field(default_factory=BinConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)
    material_bins: Mapping[Material, str] = field(default_factory=lambda: MappingProxyType({}))
    remove_finished_objects: bool = True

    def __post_init__(self) -> None:
        check_range('time_step_s', self.time_step_s, 1e-4, 0.05)
        check_range('gravity_mps2', self.gravity_mps2, 0.0, 100.0)


def belt_config_from_cell(cell: CellDescription, **overrides: float) -> BeltConfig:
    """The belt of ``cell`` (length, width, speed, upstream end); ``overrides`` win."""
    values: dict[str, float] = {'length_m': cell.belt_length_m, 'width_m': cell.belt_width_m,
                                'speed_mps': cell.belt_speed_mps,
                                'start_x_m': cell.belt_x_min_m}
    values.update(overrides)
    return BeltConfig(**values)


def camera_config_from_cell(cell: CellDescription, **overrides: Any) -> CameraConfig:
    """The camera of ``cell`` (optical-frame pose, field of view, resolution), or the default."""
    if cell.camera is None:
        return CameraConfig(**overrides)
    T = np.asarray(cell.camera.conveyor_T_camera, dtype=np.float64)
    roll, pitch, yaw = Rotation.from_matrix(T[:3, :3]).as_euler('xyz')
    values: dict[str, float] = {
        'x_m': T[0, 3], 'y_m': T[1, 3], 'z_m': T[2, 3], 'roll_rad': roll, 'pitch_rad': pitch,
        'yaw_rad': yaw, 'width_px': cell.camera.width_px, 'height_px': cell.camera.height_px,
        'horizontal_fov_rad': cell.camera.horizontal_fov_rad}
    values.update(overrides)
    return CameraConfig(**values)  # type: ignore[arg-type]


def material_bins_of(config: SimConfig, cell: CellDescription) -> dict[Material, str]:
    """The right bin per material: ``config.material_bins``, else the cell's, else the name."""
    bins: dict[Material, str] = {}
    for material in SORTED_MATERIALS:
        name = config.material_bins.get(material) or cell.material_bins.get(material.value)
        bins[material] = name or material.value
    return bins
