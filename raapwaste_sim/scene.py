"""Static and kinematic scenery of the cell, built into a connected pybullet client.

The belt is a row of kinematic slats (mass 0 bodies with a base velocity): Bullet's contact
solver takes a kinematic body's velocity into account, so friction carries whatever lies on a
slat at exactly the belt speed, with no per-object velocity hacks. A slat that has run past the
belt's end (where nothing rests on it any more) is moved back to the belt's start, like a real
slat conveyor's return run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pybullet
from scipy.spatial.transform import Rotation

from raapwaste_robots.model import CellDescription, CollisionShape, ShapeKind
from raapwaste_sim.config import BeltConfig, SimConfig
from raapwaste_sim.events import BinRegion, CellRegions
from raapwaste_sim.mount import RobotMount
from raapwaste_sim.trajectory import FloatArray

BELT_RGBA = (0.18, 0.18, 0.20, 1.0)
STEEL_RGBA = (0.45, 0.47, 0.50, 1.0)
BIN_RGBA = (0.15, 0.45, 0.20, 1.0)
SLAT_THICKNESS_M = 0.05


def pose_of(T: FloatArray) -> tuple[list[float], list[float]]:
    """(position, xyzw quaternion) of a 4x4 transform."""
    return list(map(float, T[:3, 3])), list(map(float, Rotation.from_matrix(T[:3, :3]).as_quat()))


def transform_of(position: Sequence[float], quaternion: Sequence[float]) -> FloatArray:
    """4x4 transform from a position and an xyzw quaternion."""
    T = np.eye(4)
    # pybullet's C helper: ~30x faster than scipy for one quaternion, and this runs per step.
    T[:3, :3] = np.reshape(pybullet.getMatrixFromQuaternion(quaternion), (3, 3))
    T[:3, 3] = position
    return T


def add_box(client: Any, half_extents: Sequence[float], position: Sequence[float],
            quaternion: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
            rgba: Sequence[float] = STEEL_RGBA, friction: float = 0.6) -> int:
    """A static (mass 0) box; returns its body id."""
    col = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=list(half_extents))
    vis = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=list(half_extents),
                                   rgbaColor=list(rgba))
    body = client.createMultiBody(0.0, col, vis, basePosition=list(position),
                                  baseOrientation=list(quaternion))
    client.changeDynamics(body, -1, lateralFriction=friction)
    return int(body)


def add_shape(client: Any, shape: CollisionShape, rgba: Sequence[float] = STEEL_RGBA) -> int:
    """A static body for one of the cell's collision primitives (its frame in the conveyor)."""
    position, quaternion = pose_of(shape.conveyor_T_shape)
    if shape.kind is ShapeKind.BOX:
        return add_box(client, [p / 2.0 for p in shape.params], position, quaternion, rgba)
    if shape.kind is ShapeKind.SPHERE:
        kwargs: dict[str, Any] = {'radius': shape.params[0]}
        geom = pybullet.GEOM_SPHERE
    elif shape.kind is ShapeKind.CYLINDER:
        kwargs = {'radius': shape.params[0], 'height': shape.params[1]}
        geom = pybullet.GEOM_CYLINDER
    else:
        kwargs = {'radius': shape.params[0], 'height': shape.params[1]}
        geom = pybullet.GEOM_CAPSULE
    col = client.createCollisionShape(geom, **kwargs)
    vis_kwargs = dict(kwargs)
    if 'height' in vis_kwargs:
        vis_kwargs['length'] = vis_kwargs.pop('height')
    vis = client.createVisualShape(geom, rgbaColor=list(rgba), **vis_kwargs)
    return int(client.createMultiBody(0.0, col, vis, basePosition=position,
                                      baseOrientation=quaternion))


class SlatBelt:
    """The moving belt: kinematic slats covering [start_x_m, end_x_m] at all times."""

    def __init__(self, client: Any, config: BeltConfig) -> None:
        self._client = client
        self._config = config
        self._count = int(math.ceil(config.length_m / config.slat_length_m)) + 1
        half = [config.slat_length_m / 2.0, config.width_m / 2.0, SLAT_THICKNESS_M / 2.0]
        col = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        vis = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half,
                                       rgbaColor=list(BELT_RGBA))
        # Slat 0 starts one slat upstream of the belt start, so the slats always cover it.
        # A slat is at x0 + travelled; nothing needs doing until the lead slat runs off the end.
        self._x0 = config.start_x_m + (np.arange(self._count) - 0.5) * config.slat_length_m
        self._travelled_m = 0.0
        self._wrap_at_m = self._next_wrap()
        self._bodies = []
        for x in self._x0:
            body = client.createMultiBody(0.0, col, vis,
                                          basePosition=[float(x), 0.0, -SLAT_THICKNESS_M / 2])
            client.changeDynamics(body, -1, lateralFriction=config.friction)
            client.resetBaseVelocity(body, [config.speed_mps, 0.0, 0.0])
            self._bodies.append(int(body))

    @property
    def bodies(self) -> tuple[int, ...]:
        return tuple(self._bodies)

    @property
    def slat_x_m(self) -> FloatArray:
        """Each slat's centre x now."""
        return self._x0 + self._travelled_m

    def sync(self) -> None:
        """Put every slat where it is now (after physics steps were skipped)."""
        speed = self._config.speed_mps
        for body, x in zip(self._bodies, self.slat_x_m):
            self._client.resetBasePositionAndOrientation(
                body, [float(x), 0.0, -SLAT_THICKNESS_M / 2.0], [0.0, 0.0, 0.0, 1.0])
            self._client.resetBaseVelocity(body, [speed, 0.0, 0.0])

    def _next_wrap(self) -> float:
        """The travel at which the lead slat's upstream edge passes the belt's end."""
        cfg = self._config
        return cfg.end_x_m + cfg.slat_length_m / 2.0 - float(self._x0.max())

    def after_step(self, dt_s: float) -> None:
        """Follow the slats' motion; move a slat that ran past the end back to the start."""
        cfg = self._config
        self._travelled_m += cfg.speed_mps * dt_s
        if self._travelled_m < self._wrap_at_m:  # the common case: one float compare a step
            return
        x = self._x0 + self._travelled_m
        for i in np.flatnonzero(x - cfg.slat_length_m / 2.0 >= cfg.end_x_m):
            self._x0[i] -= self._count * cfg.slat_length_m
            self._client.resetBasePositionAndOrientation(
                self._bodies[i], [float(self._x0[i] + self._travelled_m), 0.0,
                                  -SLAT_THICKNESS_M / 2.0], [0.0, 0.0, 0.0, 1.0])
            self._client.resetBaseVelocity(self._bodies[i], [cfg.speed_mps, 0.0, 0.0])
        self._wrap_at_m = self._next_wrap()


def add_conveyor_frame(client: Any, belt: BeltConfig) -> int:
    """The conveyor's body under the slats, down to the floor."""
    height = -SLAT_THICKNESS_M - belt.floor_z_m
    return add_box(client, [belt.length_m / 2.0, belt.width_m / 2.0, height / 2.0],
                   [belt.start_x_m + belt.length_m / 2.0, 0.0, belt.floor_z_m + height / 2.0])


def add_floor(client: Any, belt: BeltConfig) -> int:
    col = client.createCollisionShape(pybullet.GEOM_PLANE)
    vis = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=[50.0, 50.0, 0.001],
                                   rgbaColor=[0.7, 0.7, 0.68, 1.0])
    return int(client.createMultiBody(0.0, col, vis, basePosition=[0.0, 0.0, belt.floor_z_m]))


def add_bin(client: Any, name: str, conveyor_T_bin: FloatArray, size_m: Sequence[float],
            wall_m: float, build: bool = True) -> tuple[BinRegion, list[int]]:
    """An open box: frame at the rim centre, ``size_m`` = outer (x, y, depth).

    Args:
        build: False when the cell's static shapes already hold the bin's floor and walls;
            only the region is returned then.
    """
    hx, hy, depth = size_m[0] / 2.0, size_m[1] / 2.0, size_m[2]
    region = BinRegion(name, conveyor_T_bin.copy(), hx - wall_m, hy - wall_m, depth - wall_m)
    if not build:
        return region, []
    t = wall_m
    parts = [  # (half extents, centre in the bin frame)
        ((hx, hy, t / 2.0), (0.0, 0.0, -depth + t / 2.0)),
        ((t / 2.0, hy, depth / 2.0), (hx - t / 2.0, 0.0, -depth / 2.0)),
        ((t / 2.0, hy, depth / 2.0), (-hx + t / 2.0, 0.0, -depth / 2.0)),
        ((hx - t, t / 2.0, depth / 2.0), (0.0, hy - t / 2.0, -depth / 2.0)),
        ((hx - t, t / 2.0, depth / 2.0), (0.0, -hy + t / 2.0, -depth / 2.0)),
    ]
    _, quaternion = pose_of(conveyor_T_bin)
    bodies = []
    for half, centre in parts:
        position = conveyor_T_bin[:3, :3] @ np.array(centre) + conveyor_T_bin[:3, 3]
        bodies.append(add_box(client, half, position, quaternion, BIN_RGBA))
    return region, bodies


def add_stand(client: Any, conveyor_T_base: FloatArray, belt: BeltConfig) -> list[int]:
    """A default stand for the robot base when the cell describes none.

    Beside the belt: a column from the floor to the base. Over the belt: a portal whose beam
    carries the base (above it for an upright base, below it for a ceiling mount).
    """
    x, y, z = (float(v) for v in conveyor_T_base[:3, 3])
    floor = belt.floor_z_m
    if z <= floor + 0.05:
        return []
    if abs(y) > belt.width_m / 2.0 + 0.08:
        height = z - floor
        return [add_box(client, [0.08, 0.08, height / 2.0], [x, y, floor + height / 2.0])]
    upright = conveyor_T_base[2, 2] > 0.0
    beam_z = z - 0.04 if upright else z + 0.04
    post_y = belt.width_m / 2.0 + 0.12
    height = beam_z - floor
    bodies = [add_box(client, [0.05, 0.05, height / 2.0], [x, s * post_y, floor + height / 2.0])
              for s in (-1.0, 1.0)]
    bodies.append(add_box(client, [0.06, post_y + 0.05, 0.04], [x, 0.0, beam_z]))
    return bodies


def build_cell(client: Any, config: SimConfig, cell: CellDescription,
               robots: Sequence[RobotMount]) -> tuple[SlatBelt, CellRegions, dict[int, str]]:
    """Floor, belt, the cell's static shapes and bins, and each robot's stand, into
    ``client``.

    The cell's ``'belt'`` slab is replaced by the moving slats; a cell without static shapes
    gets a default conveyor frame, a robot without a stand a default one (:func:`add_stand`).

    Returns:
        The belt, the regions that tell where a piece ended up, and the fixed bodies (id ->
        name) a robot must never touch (all but the slats).
    """
    fixed = {add_floor(client, config.belt): 'floor'}
    belt = SlatBelt(client, config.belt)
    static_names = {shape.name for shape in cell.static}
    for shape in cell.static:
        if shape.name != 'belt':
            fixed[add_shape(client, shape, BIN_RGBA if '#' in shape.name else STEEL_RGBA)] = \
                shape.name
    if not cell.static:
        fixed[add_conveyor_frame(client, config.belt)] = 'conveyor_frame'
    regions = []
    for name, conveyor_T_bin in cell.bins.items():
        default = (config.bins.size_x_m, config.bins.size_y_m, config.bins.depth_m)
        size = tuple(cell.bin_sizes_m.get(name, default))
        built = any(n.startswith(f'{name}#') for n in static_names)
        wall_m = cell.bin_walls_m.get(name, config.bins.wall_m)  # the cell's, as checked
        region, walls = add_bin(client, name, np.asarray(conveyor_T_bin), size, wall_m,
                                build=not built)
        regions.append(region)
        fixed.update({body: f'{name}#wall' for body in walls})
    for robot in robots:
        for shape in robot.stand:
            fixed[add_shape(client, shape)] = shape.name
        if not robot.stand:
            fixed.update({body: 'stand' for body in add_stand(client, robot.conveyor_T_base,
                                                              config.belt)})
    b = config.belt
    return belt, CellRegions(b.start_x_m, b.end_x_m, b.width_m / 2.0, b.floor_z_m,
                             tuple(regions)), fixed
