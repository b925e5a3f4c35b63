"""The sim node's parameters, declared once, and the pure factory that builds its world.

``SIM_PARAMS`` is the complete list (name, default, description with unit, range); the node
declares them with descriptors, :meth:`SimSettings.from_values` turns the checked values into
frozen records, and :func:`build_world` makes the (unconnected) :class:`SimWorld`. No rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from raapwaste_robots import load_cell, load_robot
from raapwaste_robots.line import line_cell, line_members, station_values
from raapwaste_robots.materials import SORTED_MATERIALS
from raapwaste_robots.model import RobotConfigError
from raapwaste_robots.selection import LINE_SELECTION_PARAMS
from raapwaste_runtime.parameters import ParamSpec
from raapwaste_sim.config import (
    SHAPE_BANK_MAX,
    CameraConfig,
    DriveConfig,
    GripperSimConfig,
    SimConfig,
    SpawnConfig,
    belt_config_from_cell,
)
from raapwaste_sim.controller import ControllerConfig
from raapwaste_sim.errors import SimConfigError
from raapwaste_sim.mount import at_offset, mount_from_model
from raapwaste_sim.pacing import STEPS_PER_BATCH, PaceConfig, smallest_lag_s
from raapwaste_sim.world import SimWorld

NODE_NAME = 'raapwaste_sim'
_CAM = CameraConfig()

SIM_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec('robot', 'ur5e', 'Robot of config/robots/<name>.yaml; a line of robots along '
              'the belt joins several by commas, upstream first (delta,ur5e).',
              read_only=True),
    ParamSpec('gripper', 'vacuum', 'Gripper mounted on the robot (in a line: on each, or one '
              'each joined by commas).', choices=('vacuum', 'finger'), joined=True,
              read_only=True),
    ParamSpec('config_dir', '', 'config/ directory; empty = the repository\'s.',
              read_only=True),
    *LINE_SELECTION_PARAMS,
    ParamSpec('seed', 1, 'Seed of the trial\'s random generator (arrivals, shapes).', 0,
              2**31 - 1, read_only=True),
    ParamSpec('real_time_factor', 1.0, 'Sim time per wall time; 0 = as fast as possible, '
              'for open-loop use only (recording, datasets): the closed loop\'s DDS round '
              'trips are wall time, so a trial needs a finite factor the graph keeps up with.',
              0.0, 1000.0),
    ParamSpec('placement_rate_per_min', 20.0, 'PR: Poisson arrivals, objects per minute.',
              0.0, 600.0, read_only=True),
    ParamSpec('line.station_spacing_m', 2.0, 'In a line of robots, how far downstream of the '
              'one before each robot stands (with its cell), m along the belt.', 0.5, 20.0,
              read_only=True),
    ParamSpec('belt.speed_mps', 0.35, 'Belt speed along +x, m/s.', 0.0, 5.0, read_only=True),
    ParamSpec('spawn.x_m', -2.0, 'Where objects are placed on the belt, m (conveyor x).',
              -100.0, 100.0, read_only=True),
    ParamSpec('spawn.lateral_sigma_m', 0.08, 'Std dev of the lateral position, m.', 0.0, 5.0,
              read_only=True),
    ParamSpec('spawn.lateral_limit_m', 0.22, 'Lateral positions are clipped to +-this, m.',
              0.0, 5.0, read_only=True),
    ParamSpec('spawn.size_min_m', 0.025, 'Smallest largest-dimension of a piece, m.', 0.005,
              1.0, read_only=True),
    ParamSpec('spawn.size_max_m', 0.15, 'Largest largest-dimension of a piece, m.', 0.005,
              1.0, read_only=True),
    ParamSpec('spawn.shape_bank_size', 256, 'Pieces with shapes of their own; later pieces '
              'reuse theirs (pybullet keeps every shape it made until the sim ends).', 1,
              SHAPE_BANK_MAX, read_only=True),
    ParamSpec('spawn.material_probs', [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
              'Probabilities of stone, wood, plastic (normalised).', 0.0, 1.0,
              read_only=True),
    ParamSpec('camera.enabled', True, 'Render and publish camera images.', read_only=True),
    ParamSpec('camera.rate_hz', 5.0, 'Camera frames per sim second (~0.1 s wall each).',
              0.0, 100.0, read_only=True),
    ParamSpec('camera.x_m', _CAM.x_m, 'Optical centre x, m.', -100.0, 100.0, read_only=True),
    ParamSpec('camera.y_m', _CAM.y_m, 'Optical centre y, m.', -10.0, 10.0, read_only=True),
    ParamSpec('camera.z_m', _CAM.z_m, 'Optical centre height over the belt, m.', 0.1, 10.0,
              read_only=True),
    ParamSpec('camera.yaw_rad', _CAM.yaw_rad, 'Yaw of the downward optical frame, rad '
              '(-pi/2: image top = downstream).', -2 * math.pi, 2 * math.pi, read_only=True),
    ParamSpec('camera.width_px', _CAM.width_px, 'Image width, px.', 8, 4096, read_only=True),
    ParamSpec('camera.height_px', _CAM.height_px, 'Image height, px.', 8, 4096,
              read_only=True),
    ParamSpec('camera.horizontal_fov_rad', _CAM.horizontal_fov_rad, 'Horizontal FOV, rad.',
              0.02, 3.0, read_only=True),
    ParamSpec('detector', 'perception', 'Who publishes /raapwaste/detections: ground_truth = '
              'this node, from the sim state (NOT perception); perception = the perception '
              'node, from the images.', choices=('ground_truth', 'perception'),
              read_only=True),
    ParamSpec('ground_truth_detections', False, 'Publish ground-truth detections whatever '
              'the detector (e.g. to evaluate perception under a remap).', read_only=True),
    ParamSpec('ground_truth.rate_hz', 5.0, 'Ground-truth detector updates per sim second.',
              0.1, 240.0, read_only=True),
    ParamSpec('clock.rate_hz', 80.0, '/clock messages per sim second (<= 240).', 1.0, 240.0,
              read_only=True),
    ParamSpec('joint_states.rate_hz', 80.0, '/joint_states per sim second.', 1.0, 240.0,
              read_only=True),
    ParamSpec('gripper_state.rate_hz', 48.0, '/gripper/state per sim second.', 1.0, 240.0,
              read_only=True),
    ParamSpec('pace.nodes', [], 'Nodes the sim waits for (lock-step): it never runs ahead of '
              "the sim time they report on /raapwaste/pace by more than pace.max_lag_s; empty = "
              "no pacing. The launch description fills it (its paced nodes).", read_only=True),
    ParamSpec('pace.max_lag_s', 0.05, 'Sim time the clock may run ahead of the slowest paced '
              'node, s.', 1e-3, 10.0, read_only=True),
    ParamSpec('pace.silence_timeout_s', 10.0, 'Wall time after which a silent paced node no '
              'longer holds the sim back (the trial is then not valid), s.', 0.1, 3600.0,
              read_only=True),
    ParamSpec('drive.servo_lag_s', 0.01, 'Time constant of the joint drives\' position loop, '
              's (with velocity feed-forward); 0 = joints set to the command exactly.', 0.0,
              1.0, read_only=True),
    ParamSpec('drive.velocity_limit_factor', 1.0, 'The drives\' velocity limits over the robot '
              "model's (config/robots/<robot>.yaml).", 0.1, 100.0, read_only=True),
    ParamSpec('drive.acceleration_limit_factor', 3.0, 'The drives\' acceleration limits over '
              "the robot model's, which are the planner's, below what the drives can give.",
              0.1, 1000.0, read_only=True),
    ParamSpec('controller.path_position_tolerance', 0.0, 'Default path tolerance, rad or m '
              "(JTC's constraints.<joint>.trajectory); 0 = not checked (Jazzy's default).",
              0.0, 100.0, read_only=True),
    ParamSpec('controller.goal_position_tolerance', 0.0, 'Default goal tolerance, rad or m '
              "(JTC's constraints.<joint>.goal); 0 = not checked (Jazzy's default).", 0.0,
              100.0, read_only=True),
    ParamSpec('controller.stopped_velocity_tolerance', 0.01, 'Default goal velocity '
              "tolerance, rad/s or m/s (JTC's constraints.stopped_velocity_tolerance); 0 = not "
              'checked.', 0.0, 100.0, read_only=True),
    ParamSpec('controller.goal_time_tolerance_s', 0.0, 'Default goal time tolerance, s '
              "(JTC's constraints.goal_time); 0 = wait indefinitely (Jazzy's default).", 0.0,
              100.0, read_only=True),
    ParamSpec('controller.allow_nonzero_velocity_at_trajectory_end', False, 'Accept '
              "trajectories that end moving (JTC's parameter of that name): a plan's tracking "
              'segment ends at belt speed.', read_only=True),
    ParamSpec('controller.splice_at_start_time', False, 'A goal stamped to start later takes '
              'over a running trajectory at its start time, as ROS 1 JTC splices (false: at '
              "once, as Jazzy's JTC, with a spline from the state at acceptance): the "
              "executor's segments sent ahead of their stamps then continue the motion "
              'exactly.', read_only=True),
    ParamSpec('disturbance.offset', [0.2], 'Joint offsets of the push injected by '
              '/raapwaste/sim/push, rad or m, in joint order (missing joints: 0).', -3.2, 3.2),
    ParamSpec('disturbance.duration_s', 0.5, 'How long the push lasts, sim s.', 0.0, 60.0),
    ParamSpec('gripper.vacuum_centre_tolerance_m', 0.02, 'Vacuum attaches when the cup and '
              'object centres are this close in xy, m.', 0.0, 0.2, read_only=True),
    ParamSpec('gripper.contact_margin_m', 0.006, 'TCP-to-surface distance that counts as '
              'touching, m.', 1e-4, 0.1, read_only=True),
)


@dataclass(frozen=True)
class SimSettings:
    """The node's configuration as plain records."""

    robot: str
    gripper: str
    config_dir: Path | None
    seed: int
    real_time_factor: float
    sim: SimConfig
    controller: ControllerConfig
    pace: PaceConfig
    ground_truth_detections: bool
    ground_truth_rate_hz: float
    camera_enabled: bool
    clock_rate_hz: float
    joint_states_rate_hz: float
    gripper_state_rate_hz: float
    disturbance_offset: tuple[float, ...] = ()
    disturbance_duration_s: float = 0.5
    cell: str = 'shared'
    motion_profile: str = 'default'
    station_spacing_m: float = 2.0
    """In a line, robot k stands k x this downstream of the first (see raapwaste_robots.line)."""

    @staticmethod
    def from_values(values: Mapping[str, Any]) -> SimSettings:
        """Records from checked parameter values (names as in ``SIM_PARAMS``).

        Raises:
            SimConfigError: A combination is invalid (e.g. size_min_m > size_max_m).
        """
        v: dict[str, Any] = {spec.name: spec.default for spec in SIM_PARAMS}
        v.update(values)
        probs = list(v['spawn.material_probs'])
        if len(probs) != len(SORTED_MATERIALS):
            names = ', '.join(m.value for m in SORTED_MATERIALS)
            raise SimConfigError(f'spawn.material_probs needs {len(SORTED_MATERIALS)} values '
                                 f'({names}), got {probs}')
        config_dir = Path(v['config_dir']) if v['config_dir'] else None
        try:
            cell = load_cell(config_dir, name=str(v['cell']))
        except RobotConfigError as exc:
            raise SimConfigError(f'cell: {exc}') from exc
        try:
            sim = SimConfig(
                belt=belt_config_from_cell(cell, speed_mps=float(v['belt.speed_mps'])),
                spawn=SpawnConfig(
                    rate_per_min=float(v['placement_rate_per_min']), spawn_x_m=v['spawn.x_m'],
                    lateral_sigma_m=v['spawn.lateral_sigma_m'],
                    lateral_limit_m=v['spawn.lateral_limit_m'],
                    size_min_m=v['spawn.size_min_m'], size_max_m=v['spawn.size_max_m'],
                    shape_bank_size=int(v['spawn.shape_bank_size']),
                    material_probs=MappingProxyType(
                        dict(zip(SORTED_MATERIALS, map(float, probs))))),
                camera=CameraConfig(
                    x_m=v['camera.x_m'], y_m=v['camera.y_m'], z_m=v['camera.z_m'],
                    yaw_rad=v['camera.yaw_rad'], width_px=int(v['camera.width_px']),
                    height_px=int(v['camera.height_px']),
                    horizontal_fov_rad=v['camera.horizontal_fov_rad'],
                    rate_hz=v['camera.rate_hz'] if v['camera.enabled'] else 0.0),
                gripper=GripperSimConfig(
                    vacuum_centre_tolerance_m=v['gripper.vacuum_centre_tolerance_m'],
                    contact_margin_m=v['gripper.contact_margin_m']),
                drive=DriveConfig(
                    servo_lag_s=v['drive.servo_lag_s'],
                    velocity_limit_factor=v['drive.velocity_limit_factor'],
                    acceleration_limit_factor=v['drive.acceleration_limit_factor']))
            controller = ControllerConfig(
                path_position_tolerance=v['controller.path_position_tolerance'],
                goal_position_tolerance=v['controller.goal_position_tolerance'],
                stopped_velocity_tolerance=v['controller.stopped_velocity_tolerance'],
                goal_time_tolerance_s=v['controller.goal_time_tolerance_s'],
                allow_nonzero_velocity_at_trajectory_end=v[
                    'controller.allow_nonzero_velocity_at_trajectory_end'],
                splice_at_start_time=v['controller.splice_at_start_time'])
            pace = PaceConfig(nodes=tuple(str(n) for n in v['pace.nodes'] if n),
                              max_lag_s=v['pace.max_lag_s'],
                              silence_timeout_s=v['pace.silence_timeout_s'])
        except ValueError as exc:
            raise SimConfigError(str(exc)) from exc
        floor_s = smallest_lag_s(1.0 / float(v['clock.rate_hz']), sim.time_step_s)
        if pace.nodes and not pace.max_lag_s > floor_s:
            raise SimConfigError(
                f"pace.max_lag_s {pace.max_lag_s:g}: must be > {floor_s:.4f} s (a /clock period "
                f"plus {STEPS_PER_BATCH} physics steps), or the sim waits for its paced nodes "
                f'forever; allowed range ({floor_s:.4f}, 10]')
        return SimSettings(
            robot=v['robot'], gripper=v['gripper'], config_dir=config_dir, seed=int(v['seed']),
            cell=str(v['cell']), motion_profile=str(v['motion_profile']),
            station_spacing_m=float(v['line.station_spacing_m']),
            real_time_factor=float(v['real_time_factor']), sim=sim, controller=controller,
            pace=pace,
            ground_truth_detections=(bool(v['ground_truth_detections'])
                                     or v['detector'] == 'ground_truth'),
            ground_truth_rate_hz=float(v['ground_truth.rate_hz']),
            camera_enabled=bool(v['camera.enabled']), clock_rate_hz=float(v['clock.rate_hz']),
            joint_states_rate_hz=float(v['joint_states.rate_hz']),
            gripper_state_rate_hz=float(v['gripper_state.rate_hz']),
            disturbance_offset=tuple(float(x) for x in v['disturbance.offset']),
            disturbance_duration_s=float(v['disturbance.duration_s']))


LINE_PARAMS = ('robot', 'gripper', 'cell', 'motion_profile')
"""The parameters that may give each robot of a line its own value (joined by commas)."""


def line_settings(values: Mapping[str, Any]) -> list[SimSettings]:
    """Each robot's settings from checked parameter values: ``robot`` names one, or a line
    joined by commas (upstream first), and each of ``LINE_PARAMS`` gives one value for all or
    one each (:func:`raapwaste_robots.line.station_values`).

    Raises:
        SimConfigError: A list of the wrong length, or a robot's combination is invalid.
    """
    v: dict[str, Any] = {spec.name: spec.default for spec in SIM_PARAMS}
    v.update(values)
    count = len(line_members(v['robot']))
    try:
        each = {name: station_values(v[name], count, name) for name in LINE_PARAMS}
    except ValueError as exc:
        raise SimConfigError(str(exc)) from exc
    return [SimSettings.from_values({**v, **{name: each[name][k] for name in LINE_PARAMS}})
            for k in range(count)]


def station_offsets(stations: Sequence[SimSettings]) -> list[float]:
    """Where each robot of a line stands along the belt from where its files put it, m: robot
    k (0 upstream) ``k x station_spacing_m`` of the first's settings."""
    return [k * stations[0].station_spacing_m for k in range(len(stations))]


def build_world(settings: SimSettings) -> SimWorld:
    """The trial's world (not yet connected): robot, cell and config from the settings.

    Raises:
        SimConfigError: The robot or gripper is unknown or its files are bad.
    """
    return build_line_world([settings], [0.0])


def build_line_world(stations: Sequence[SimSettings], offsets_m: Sequence[float]) -> SimWorld:
    """The world of a line (not yet connected): robot k with its gripper and cell from
    ``stations[k]``, ``offsets_m[k]`` along the belt (:mod:`raapwaste_robots.line`); the belt,
    the pieces, the seed and the controller from the first.

    Raises:
        SimConfigError: A robot or gripper is unknown, its files are bad, or the cells' belts
            differ.
    """
    mounts, cells = [], []
    try:
        for settings, offset_m in zip(stations, offsets_m):
            model = load_robot(settings.robot, settings.gripper, settings.config_dir,
                               cell=settings.cell, motion_profile=settings.motion_profile)
            mounts.append(at_offset(mount_from_model(model), offset_m))
            cells.append(load_cell(settings.config_dir, name=settings.cell))
        cell = line_cell(cells, offsets_m)
    except (RobotConfigError, ValueError) as exc:
        raise SimConfigError(f'robot/gripper/cell: {exc}') from exc
    first = stations[0]
    return SimWorld(first.sim, mounts, cell, np.random.default_rng(first.seed),
                    first.controller, event_history=False)
