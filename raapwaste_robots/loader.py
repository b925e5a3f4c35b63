"""Build robot models, grippers and the cells from ``config/`` and ``urdf/``.

A robot is discovered from its file alone: ``config/robots/<name>.yaml`` names the class that
implements it (``model: 'package.module:Class'``), its URDF, limits and motion profiles, base
pose, home and per-gripper tool offsets. Adding a robot therefore touches no code outside its
own kinematics module.

A cell is ``config/cells/<name>.yaml``: the belt, the bins or chutes, the material -> bin map,
fixed frames and the camera, and, per robot that sorts in it, the joint configuration above
each bin (``place_configurations.<robot>.<bin>``). The robot's own cell carries the robot's
name (``cells/ur5e.yaml``: the cell an integrator designs around the UR5e); ``shared`` is the
one cell every robot reaches, for like-for-like comparisons.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import numpy as np

from raapwaste_robots.base import RobotSpec
from raapwaste_robots.config import DEFAULT_CONFIG_DIR, Section, read_parameters
from raapwaste_robots.model import (
    CameraDescription,
    CellDescription,
    CollisionShape,
    FloatArray,
    GripperKind,
    GripperModel,
    JointLimits,
    RobotConfigError,
    RobotModel,
    ShapeKind,
)
from raapwaste_robots.transforms import make_transform
from raapwaste_robots.urdf import UrdfChain

GRIPPER_KINDS = tuple(kind.value for kind in GripperKind)
SHARED_CELL = 'shared'
"""The cell of ``config/cells/shared.yaml``, within reach of every robot of ``config/robots/``."""
DEFAULT_MOTION_PROFILE = 'default'
"""The robot YAML's ``limits``; other profiles are its ``motion_profiles`` entries."""
_SHAPE_PARAMS = {ShapeKind.BOX: 3, ShapeKind.CYLINDER: 2, ShapeKind.CAPSULE: 2,
                 ShapeKind.SPHERE: 1}


def _config_dir(config_dir: Path | str | None) -> Path:
    return Path(config_dir) if config_dir is not None else DEFAULT_CONFIG_DIR


def available_robots(config_dir: Path | str | None = None) -> tuple[str, ...]:
    """Names of every robot described in ``<config_dir>/robots/`` (files with a robot section)."""
    names = []
    for path in sorted((_config_dir(config_dir) / 'robots').glob('*.yaml')):
        try:
            read_parameters(path, 'robot')
        except RobotConfigError:
            continue  # grippers.yaml and other non-robot files
        names.append(path.stem)
    return tuple(names)


def available_cells(config_dir: Path | str | None = None) -> tuple[str, ...]:
    """Names of every cell described in ``<config_dir>/cells/``."""
    return tuple(path.stem for path in sorted((_config_dir(config_dir) / 'cells').glob('*.yaml')))


def motion_profiles(name: str, config_dir: Path | str | None = None) -> tuple[str, ...]:
    """The motion profiles of robot ``name``: ``default`` and its ``motion_profiles`` keys."""
    return _profiles_of(read_parameters(_config_dir(config_dir) / 'robots' / f'{name}.yaml',
                                        'robot'))


def _profiles_of(sec: Section) -> tuple[str, ...]:
    """``default`` and the ``motion_profiles`` keys of a robot file's ``robot`` section."""
    named = sec.section('motion_profiles').keys() if sec.has('motion_profiles') else []
    return (DEFAULT_MOTION_PROFILE, *named)


def pose_of(section: Section) -> FloatArray:
    """The transform of ``xyz_m`` (required) and ``rpy_rad`` (default 0) in a section."""
    return make_transform(section.reals('xyz_m', 3),
                          section.reals('rpy_rad', 3, -2 * math.pi, 2 * math.pi,
                                        default=(0.0, 0.0, 0.0)))


def shape_of(section: Section, name: str, parent_T_frame: FloatArray) -> CollisionShape:
    """A collision primitive from ``kind``, ``params`` and its pose, placed in a parent frame."""
    kind = ShapeKind(section.string('kind', allowed=tuple(k.value for k in ShapeKind)))
    params = section.reals('params', _SHAPE_PARAMS[kind], 1e-4, 100.0)
    return CollisionShape(name, kind, tuple(params.tolist()), parent_T_frame @ pose_of(section))


def load_gripper(name: str, config_dir: Path | str | None = None,
                 flange_T_mount: FloatArray | None = None) -> GripperModel:
    """The gripper ``name`` of ``<config_dir>/robots/grippers.yaml``.

    ``flange_T_mount`` is the robot's adapter (its ``tool_offsets`` entry); the returned
    model's ``flange_T_tcp`` includes it.
    """
    grippers = read_parameters(_config_dir(config_dir) / 'robots' / 'grippers.yaml', 'grippers')
    if not grippers.has(name):
        raise RobotConfigError(
            f"{grippers.source}: no gripper '{name}', known: {grippers.keys()}")
    sec = grippers.section(name)
    mount = np.eye(4) if flange_T_mount is None else flange_T_mount
    shapes = sec.section('collision')
    opening_min = sec.real('opening_min_m', 0.0, 0.5)
    opening_max = sec.real('opening_max_m', opening_min, 0.5)
    kind = GripperKind(sec.string('kind', allowed=GRIPPER_KINDS))
    fingers = {key: sec.real(key, 0.0, high, default=0.0) for key, high in (
        ('pad_width_m', 0.2), ('pad_length_m', 0.3), ('preshape_margin_m', 0.1),
        ('tip_clearance_m', 0.1))}
    if kind is GripperKind.FINGER:  # the grasp generator, the scheduler and the sim all need these
        for key in ('pad_width_m', 'pad_length_m', 'preshape_margin_m'):
            if fingers[key] <= 0.0:
                raise RobotConfigError(f"{sec.source}: '{sec.prefix}.{key}' is required for a "
                                       'finger gripper and must be > 0')
        if not opening_max - opening_min > fingers['preshape_margin_m']:
            raise RobotConfigError(
                f"{sec.source}: '{sec.prefix}.preshape_margin_m' must be below the stroke "
                f'opening_max_m - opening_min_m = {opening_max - opening_min:g} m')
    return GripperModel(
        name=name,
        kind=kind,
        flange_T_tcp=mount @ pose_of(sec.section('tcp')),
        collision=tuple(shape_of(shapes.section(key), 'gripper' + (f'#{key}' if i else ''),
                                 np.eye(4)) for i, key in enumerate(shapes.keys())),
        opening_min_m=opening_min,
        opening_max_m=opening_max,
        close_time_s=sec.real('close_time_s', 0.0, 5.0),
        open_time_s=sec.real('open_time_s', 0.0, 5.0),
        cup_radius_m=sec.real('cup_radius_m', 0.0, 0.2, default=0.0),
        **fingers,
        grip_pressure_pa=(sec.real('grip_pressure_pa', -101_325.0, -1_000.0)
                          if kind is GripperKind.VACUUM else 0.0),
    )


def _limits(sec: Section, n: int, profile: Section | None = None) -> JointLimits:
    """The ``limits`` section; a motion ``profile`` replaces any of its velocity, acceleration
    and jerk lists (positions are the robot's, whatever the profile)."""
    lower = sec.reals('lower', n, -4 * math.pi, 4 * math.pi)
    upper = sec.reals('upper', n, -4 * math.pi, 4 * math.pi)
    for i in range(n):
        if not lower[i] < upper[i]:
            raise RobotConfigError(
                f"{sec.source}: '{sec.prefix}.upper[{i}]' = {upper[i]}: must be greater than "
                f"lower[{i}] = {lower[i]}")

    def rates(key: str, high: float) -> FloatArray:
        source = profile if profile is not None and profile.has(key) else sec
        return source.reals(key, n, 1e-6, high)

    return JointLimits(lower, upper, rates('velocity', 100.0), rates('acceleration', 1e4),
                       rates('jerk', 1e6))


def _configuration(sec: Section, key: str, limits: JointLimits) -> FloatArray:
    q = sec.reals(key, len(limits.lower))
    if not limits.within(q):
        raise RobotConfigError(
            f"{sec.source}: '{sec.prefix}.{key}' = {q.tolist()}: must lie within the joint "
            f'limits [{limits.lower.tolist()}, {limits.upper.tolist()}]')
    return q


def load_robot(name: str, gripper: str = 'vacuum',
               config_dir: Path | str | None = None,
               urdf_dir: Path | str | None = None, *,
               cell: str = SHARED_CELL,
               motion_profile: str = DEFAULT_MOTION_PROFILE) -> RobotModel:
    """The robot model ``name`` with ``gripper`` mounted, from config and URDF.

    Args:
        name: file stem in ``<config_dir>/robots/`` (``ur5e``, ``delta``, ``gantry``, ...).
        gripper: a gripper of ``grippers.yaml`` the robot has a ``tool_offsets`` entry for.
        config_dir: the ``config/`` directory (default: the repository's).
        urdf_dir: where the URDFs are (default: ``<config_dir>/../urdf``).
        cell: the cell of ``<config_dir>/cells/`` the robot sorts in; its place
            configurations are the cell's for this robot.
        motion_profile: ``default`` (the ``limits`` section) or a key of the robot's
            ``motion_profiles`` (e.g. ``conservative``), whose rates replace the limits'.

    Raises:
        RobotConfigError: a missing file or key, or a value outside its allowed range.
    """
    cdir = _config_dir(config_dir)
    path = cdir / 'robots' / f'{name}.yaml'
    if not path.is_file():
        raise RobotConfigError(
            f"robot '{name}': no {path}; known robots: {available_robots(cdir)}")
    sec = read_parameters(path, 'robot')
    joint_names = sec.strings('joint_names')
    if len(set(joint_names)) != len(joint_names):
        raise RobotConfigError(f"{path}: 'robot.joint_names' = {joint_names}: must be unique")
    n = len(joint_names)
    profiles = _profiles_of(sec)
    if motion_profile not in profiles:
        raise RobotConfigError(f"{path}: no motion profile '{motion_profile}'; allowed: "
                               f'{profiles}')
    limits = _limits(sec.section('limits'), n,
                     None if motion_profile == DEFAULT_MOTION_PROFILE
                     else sec.section('motion_profiles').section(motion_profile))
    offsets = sec.section('tool_offsets')
    if not offsets.has(gripper):
        raise RobotConfigError(
            f"{path}: 'robot.tool_offsets' has no entry for gripper '{gripper}'; "
            f'allowed: {offsets.keys()}')
    conveyor_T_base = pose_of(sec.section('base'))
    places = _cell_places(cdir, cell, sec.string('name'))
    stand = sec.section('stand') if sec.has('stand') else None
    ignore = sec.strings('ignore_pairs') if sec.has('ignore_pairs') else ()
    pairs = []
    for entry in ignore:
        bodies = entry.split(':')
        if len(bodies) != 2:
            raise RobotConfigError(
                f"{path}: 'robot.ignore_pairs' entry {entry!r}: must be 'body_a:body_b'")
        pairs.append(frozenset(bodies))
    udir = Path(urdf_dir) if urdf_dir is not None else cdir.parent / 'urdf'
    spec = RobotSpec(
        name=sec.string('name'),
        joint_names=joint_names,
        limits=limits,
        conveyor_T_base=conveyor_T_base,
        home=_configuration(sec, 'home', limits),
        place_configurations={key: _configuration(places, key, limits) for key in places.keys()},
        gripper=load_gripper(gripper, cdir, pose_of(offsets.section(gripper))),
        urdf=UrdfChain(udir / sec.string('urdf')),
        flange_link=sec.string('flange_link'),
        joint_weights=sec.reals('joint_weights', n, 0.0, 100.0, default=(1.0,) * n),
        kinematics=sec.section('kinematics'),
        workspace=sec.section('workspace'),
        stand=() if stand is None else tuple(
            shape_of(stand.section(key), key, conveyor_T_base) for key in stand.keys()),
        ignore_pairs=frozenset(pairs),
    )
    return _model_class(sec)(spec)


def _cell_places(config_dir: Path, cell: str, robot: str) -> Section:
    """The place configurations of ``robot`` in ``cell`` (refused when the cell has none)."""
    sec = read_parameters(_cell_path(config_dir, cell), 'cell')
    places = sec.section('place_configurations')
    if not places.has(robot):
        raise RobotConfigError(
            f"{places.source}: cell '{cell}' has no place configurations for robot '{robot}' "
            f'(it is laid out for: {places.keys()})')
    return places.section(robot)


def _cell_path(config_dir: Path, cell: str) -> Path:
    path = config_dir / 'cells' / f'{cell}.yaml'
    if not path.is_file():
        raise RobotConfigError(f"cell '{cell}': no {path}; known cells: "
                               f'{available_cells(config_dir)}')
    return path


def _model_class(sec: Section) -> type:
    target = sec.string('model')
    module_name, _, class_name = target.partition(':')
    try:
        cls = getattr(importlib.import_module(module_name), class_name)
    except (ImportError, AttributeError) as err:
        raise RobotConfigError(
            f"{sec.source}: 'robot.model' = {target!r}: must name an importable "
            "'package.module:Class'") from err
    if not isinstance(cls, type):
        raise RobotConfigError(f"{sec.source}: 'robot.model' = {target!r} is not a class")
    return cls


def load_cell(config_dir: Path | str | None = None, path: Path | str | None = None,
              name: str = SHARED_CELL) -> CellDescription:
    """The cell (belt, bins, static frames, camera) ``<config_dir>/cells/<name>.yaml``, or
    the file ``path``."""
    file = Path(path) if path is not None else _cell_path(_config_dir(config_dir), name)
    sec = read_parameters(file, 'cell')
    belt = sec.section('belt')
    length = belt.real('length_m', 0.5, 100.0)
    width = belt.real('width_m', 0.1, 5.0)
    x_min = belt.real('x_min_m', -100.0, 100.0)
    thickness = belt.real('thickness_m', 0.001, 1.0)
    static = [CollisionShape('belt', ShapeKind.BOX, (length, width, thickness),
                             make_transform((x_min + length / 2, 0.0, -thickness / 2)))]
    bins: dict[str, FloatArray] = {}
    sizes: dict[str, FloatArray] = {}
    walls: dict[str, float] = {}
    bins_sec = sec.section('bins')
    for key in bins_sec.keys():
        bsec = bins_sec.section(key)
        bins[key] = pose_of(bsec)
        sizes[key] = bsec.reals('size_m', 3, 0.05, 5.0)
        walls[key] = bsec.real('wall_m', 0.001, 0.2)
        static += _bin_walls(key, bins[key], sizes[key], walls[key])
    if sec.has('static'):
        ssec = sec.section('static')
        static += [shape_of(ssec.section(key), key, np.eye(4)) for key in ssec.keys()]
    mats = sec.section('material_bins')
    material_bins = {m: mats.string(m, allowed=tuple(bins)) for m in mats.keys()}
    camera = sec.section('camera') if sec.has('camera') else None
    return CellDescription(
        belt_length_m=length, belt_width_m=width,
        belt_speed_mps=belt.real('speed_mps', 0.0, 5.0),
        bins=bins, static=tuple(static),
        belt_x_min_m=x_min, belt_thickness_m=thickness,
        material_bins=material_bins, bin_sizes_m=sizes, bin_walls_m=walls,
        camera=None if camera is None else _camera(camera),
        name=file.stem,
    )


def _bin_walls(name: str, conveyor_T_bin: FloatArray, size: FloatArray, wall: float
               ) -> list[CollisionShape]:
    """An open-top bin as a floor and four walls; ``conveyor_T_bin`` is the rim centre."""
    sx, sy, sz = size.tolist()
    parts = {
        'floor': ((sx, sy, wall), (0.0, 0.0, -sz + wall / 2)),
        'wall_x_min': ((wall, sy, sz), (-sx / 2 + wall / 2, 0.0, -sz / 2)),
        'wall_x_max': ((wall, sy, sz), (sx / 2 - wall / 2, 0.0, -sz / 2)),
        'wall_y_min': ((sx, wall, sz), (0.0, -sy / 2 + wall / 2, -sz / 2)),
        'wall_y_max': ((sx, wall, sz), (0.0, sy / 2 - wall / 2, -sz / 2)),
    }
    return [CollisionShape(f'{name}#{part}', ShapeKind.BOX, dims,
                           conveyor_T_bin @ make_transform(xyz))
            for part, (dims, xyz) in parts.items()]


def _camera(sec: Section) -> CameraDescription:
    return CameraDescription(
        conveyor_T_camera=pose_of(sec),
        horizontal_fov_rad=sec.real('horizontal_fov_rad', 0.01, 3.1),
        width_px=int(sec.real('width_px', 1, 10000)),
        height_px=int(sec.real('height_px', 1, 10000)),
    )
