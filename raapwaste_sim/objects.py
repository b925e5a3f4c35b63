"""CDW-like pieces and their Poisson arrivals, as pure numpy (no physics engine).

A piece is an irregular convex polyhedron: random points near an ellipsoid's surface, their
convex hull recentred on its centroid (so the body frame is the centre of mass), scaled so its
largest dimension is drawn uniformly from [size_min_m, size_max_m]. Its middle dimension is
capped at ``grippable_max_m`` so a finger gripper can always close across it from above; its
smallest dimension is vertical so it lies stably on the belt.

Arrivals are a Poisson process with placement rate PR: exponential inter-arrival times of mean
60 / PR seconds. One injected ``numpy.random.Generator`` drives everything in a fixed order per
object (arrival gap, material, lateral position, yaw, shape, colour), so a seed makes a trial
reproducible. The first ``shape_bank_size`` pieces have shapes of their own; each later piece
takes one of theirs at random (a draw in place of the shape), so the physics engine holds a
bounded number of shapes however long the trial runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from raapwaste_robots.materials import Material
from raapwaste_sim.config import SpawnConfig
from raapwaste_sim.materials import MATERIALS

FloatArray = NDArray[np.float64]

_POINTS_PER_PIECE = 18


@dataclass(frozen=True)
class PieceShape:
    """A convex polyhedron in its body frame (origin at its centroid).

    Attributes:
        vertices_m: (N, 3) hull vertices.
        triangles: (M, 3) vertex indices, counter-clockwise seen from outside.
        volume_m3: Enclosed volume.
    """

    vertices_m: FloatArray
    triangles: NDArray[np.int32]
    volume_m3: float

    @property
    def extents_m(self) -> FloatArray:
        """Axis-aligned size along body x, y, z."""
        return np.ptp(self.vertices_m, axis=0)


@dataclass(frozen=True)
class ObjectSpec:
    """Everything needed to spawn one piece, decided before it exists in the physics engine.

    Attributes:
        object_id: Stable id of the piece in this trial (1, 2, 3, ...; 0 = no object).
        material: Its material class.
        shape: Its geometry.
        shape_index: Which of the trial's bank of shapes it is (pieces of one index share it).
        mass_kg: density × volume.
        arrival_t_s: Sim time it is due on the belt.
        y_m: Lateral position on the belt.
        yaw_rad: Rotation about z at spawn.
        rgba: Its colour.
    """

    object_id: int
    material: Material
    shape: PieceShape
    shape_index: int
    mass_kg: float
    arrival_t_s: float
    y_m: float
    yaw_rad: float
    rgba: tuple[float, float, float, float]


def make_piece_shape(rng: np.random.Generator, config: SpawnConfig) -> PieceShape:
    """Draw one irregular convex piece.

    Args:
        rng: The trial's random generator.
        config: Size range and grippable limit.

    Returns:
        The piece, largest extent in [size_min_m, size_max_m] (up to hull rounding).
    """
    largest = rng.uniform(config.size_min_m, config.size_max_m)
    middle = min(largest * rng.uniform(0.45, 1.0), config.grippable_max_m)
    smallest = min(middle * rng.uniform(0.35, 0.8), middle)
    semi_axes = np.array([largest, middle, smallest]) / 2.0
    directions = rng.normal(size=(_POINTS_PER_PIECE, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    # Radial jitter makes facets irregular, like crushed rubble rather than pebbles.
    points = directions * semi_axes * rng.uniform(0.75, 1.0, size=(_POINTS_PER_PIECE, 1))
    # Pin the extremes so the piece really has the sampled extents.
    axes_points = np.diag(semi_axes)
    points = np.vstack([points, axes_points, -axes_points])
    hull = ConvexHull(points)
    vertices = points[hull.vertices]
    remap = {int(old): new for new, old in enumerate(hull.vertices)}
    triangles = np.array([[remap[int(i)] for i in simplex] for simplex in hull.simplices],
                         dtype=np.int32)
    centroid = _hull_centroid(points, hull)
    vertices = vertices - centroid
    triangles = _orient_outward(vertices, triangles)
    return PieceShape(vertices_m=vertices, triangles=triangles, volume_m3=float(hull.volume))


def _hull_centroid(points: FloatArray, hull: ConvexHull) -> FloatArray:
    """Volume centroid of a convex hull (tetrahedra fanned from an interior point)."""
    interior = points[hull.vertices].mean(axis=0)
    tris = points[hull.simplices]
    vols = np.abs(np.einsum('ij,ij->i', tris[:, 0] - interior,
                            np.cross(tris[:, 1] - interior, tris[:, 2] - interior))) / 6.0
    centres = (tris.sum(axis=1) + interior) / 4.0
    return np.asarray((centres * vols[:, None]).sum(axis=0) / vols.sum(), dtype=np.float64)


def _orient_outward(vertices: FloatArray, triangles: NDArray[np.int32]) -> NDArray[np.int32]:
    """Flip triangles whose normal points towards the centroid (renderers cull back faces)."""
    tri = vertices[triangles]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    inward = np.einsum('ij,ij->i', normals, tri.mean(axis=1)) < 0.0
    fixed = triangles.copy()
    fixed[inward] = fixed[inward][:, ::-1]
    return fixed


class ObjectGenerator:
    """Draws the trial's sequence of pieces with Poisson arrival times.

    Args:
        config: Rate, lateral distribution, materials, sizes.
        rng: The trial's random generator (injected; its seed makes the trial reproducible).
        start_t_s: Sim time the process starts at.
    """

    def __init__(self, config: SpawnConfig, rng: np.random.Generator,
                 start_t_s: float = 0.0) -> None:
        self._config = config
        self._rng = rng
        self._t_s = start_t_s
        self._shapes: list[PieceShape] = []  # the bank: the first pieces' shapes
        self._next_id = 1  # 0 is left free: messages use it for 'no object'
        materials = [m for m, p in config.material_probs.items() if p > 0.0]
        probs = np.array([config.material_probs[m] for m in materials], dtype=np.float64)
        self._materials = materials
        self._probs = probs / probs.sum()

    @property
    def config(self) -> SpawnConfig:
        return self._config

    def next(self) -> ObjectSpec | None:
        """The next piece, or None when the rate is 0 (no arrivals)."""
        cfg = self._config
        if cfg.rate_per_min <= 0.0:
            return None
        self._t_s += float(self._rng.exponential(60.0 / cfg.rate_per_min))
        material = self._materials[int(self._rng.choice(len(self._materials), p=self._probs))]
        y_m = float(np.clip(self._rng.normal(cfg.lateral_mean_m, cfg.lateral_sigma_m),
                            -cfg.lateral_limit_m, cfg.lateral_limit_m))
        yaw = float(self._rng.uniform(-math.pi, math.pi))
        return self.make(material, self._t_s, y_m, yaw)

    def make(self, material: Material, arrival_t_s: float, y_m: float,
             yaw_rad: float) -> ObjectSpec:
        """A piece of ``material`` with the given placement (shape and colour still random)."""
        spec = MATERIALS[material]
        if len(self._shapes) < self._config.shape_bank_size:
            shape_index, shape = len(self._shapes), make_piece_shape(self._rng, self._config)
            self._shapes.append(shape)
        else:
            shape_index = int(self._rng.integers(len(self._shapes)))
            shape = self._shapes[shape_index]
        jitter = self._rng.uniform(-spec.rgb_jitter, spec.rgb_jitter, size=3)
        rgb = np.clip(np.array(spec.rgb) + jitter, 0.0, 1.0)
        object_id = self._next_id
        self._next_id += 1
        return ObjectSpec(
            object_id=object_id, material=material, shape=shape, shape_index=shape_index,
            mass_kg=spec.density_kg_m3 * shape.volume_m3, arrival_t_s=arrival_t_s, y_m=y_m,
            yaw_rad=yaw_rad, rgba=(float(rgb[0]), float(rgb[1]), float(rgb[2]), 1.0))
