"""Synthetic belt scenes drawn with OpenCV, with ground truth, for tests and benchmarks.

Not a simulator: a quick stand-in that draws textured pieces (stone: grey speckle; wood: brown
grain along the piece; plastic: one saturated colour) on a dark, slightly noisy belt, seen by a
:class:`~raapwaste_perception.projection.BeltProjector`, moving at belt speed along +x.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from raapwaste_perception.projection import BeltProjector

UInt8Image = NDArray[np.uint8]
FloatArray = NDArray[np.float64]

MATERIALS: tuple[str, ...] = ('stone', 'wood', 'plastic')


@dataclass(frozen=True)
class SyntheticObject:
    """A flat piece on the belt.

    Attributes:
        object_id: Ground-truth id.
        material: One of :data:`MATERIALS`.
        outline_m: ``(N, 2)`` outline in the piece's own frame, metres, centred near 0.
        x_m: x of the piece's origin at t = 0.
        y_m: y of the piece's origin.
        yaw_rad: Rotation of the piece about z.
        seed: Seed of its texture, so it looks the same in every frame.
    """

    object_id: int
    material: str
    outline_m: FloatArray
    x_m: float
    y_m: float
    yaw_rad: float
    seed: int

    def polygon_at(self, t_s: float, speed_mps: float) -> FloatArray:
        """Conveyor-frame outline at time ``t_s``."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        rot = np.array([[c, -s], [s, c]])
        return self.outline_m @ rot.T + np.array([self.x_m + speed_mps * t_s, self.y_m])


def rectangle(length_m: float, width_m: float) -> FloatArray:
    """Outline of a centred rectangle, long side along x."""
    a, b = length_m / 2, width_m / 2
    return np.array([[-a, -b], [a, -b], [a, b], [-a, b]])


def blob(radius_m: float, rng: np.random.Generator, vertices: int = 11,
         irregularity: float = 0.25) -> FloatArray:
    """Irregular star-convex outline, a crushed-stone stand-in."""
    ang = np.sort(rng.uniform(0, 2 * math.pi, vertices))
    r = radius_m * (1 + irregularity * rng.uniform(-1, 1, vertices))
    return np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)


def texture(material: str, shape: tuple[int, int], rng: np.random.Generator,
            grain_angle_rad: float = 0.0) -> UInt8Image:
    """A BGR texture patch of ``shape`` (rows, cols) for one material."""
    h, w = shape
    if material == 'stone':
        base = rng.uniform(130, 190)
        noise = rng.normal(0, 28, (h, w))
        grey = np.clip(base + noise, 0, 255)
        tint = rng.uniform(-8, 8, 3)
        img = np.clip(grey[..., None] + tint, 0, 255)
    elif material == 'wood':
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
        along = -xx * math.sin(grain_angle_rad) + yy * math.cos(grain_angle_rad)
        period = rng.uniform(5, 10)
        grain = 0.5 + 0.5 * np.sin(2 * math.pi * along / period + rng.uniform(0, 6))
        bgr = np.array([rng.uniform(40, 80), rng.uniform(100, 140), rng.uniform(160, 210)])
        img = bgr * (0.75 + 0.35 * grain[..., None]) + rng.normal(0, 6, (h, w, 1))
    elif material == 'plastic':
        hue = rng.uniform(0, 180)
        hsv = np.uint8([[[hue, rng.uniform(170, 255), rng.uniform(150, 240)]]])
        bgr = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0].astype(np.float64)
        img = bgr + rng.normal(0, 5, (h, w, 1))
    else:
        raise ValueError(f'material must be one of {MATERIALS}, got {material!r}')
    return np.clip(img, 0, 255).astype(np.uint8)


def belt_image(shape: tuple[int, int], rng: np.random.Generator) -> UInt8Image:
    """A dark, slightly noisy, slightly vignetted belt."""
    h, w = shape
    xx = np.linspace(-1, 1, w)[None, :]
    shade = 45 - 10 * xx ** 2
    img = shade[..., None] + np.array([2.0, 4.0, 0.0]) + rng.normal(0, 3, (h, w, 3))
    return np.clip(img, 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class RenderedFrame:
    """A frame and its ground truth: label image (0 = belt, else object id) and centroids."""

    image: UInt8Image
    labels: NDArray[np.int32]
    centroids_m: dict[int, tuple[float, float]]
    polygons_m: dict[int, FloatArray]


def render(objects: Sequence[SyntheticObject], projector: BeltProjector, t_s: float,
           speed_mps: float, rng: np.random.Generator) -> RenderedFrame:
    """Draw ``objects`` at time ``t_s``; later objects are drawn on top of earlier ones."""
    w, h = projector.intrinsics.width_px, projector.intrinsics.height_px
    img = belt_image((h, w), rng)
    labels = np.zeros((h, w), np.int32)
    centroids: dict[int, tuple[float, float]] = {}
    polys: dict[int, FloatArray] = {}
    for obj in objects:
        poly = obj.polygon_at(t_s, speed_mps)
        uv = projector.belt_to_pixels(poly)
        if not np.all(np.isfinite(uv)):
            continue
        mask = np.zeros((h, w), np.uint8)
        cv2.fillPoly(mask, [np.round(uv * 16).astype(np.int32)], 1, lineType=cv2.LINE_8,
                     shift=4)
        if not mask.any():
            continue
        tex = texture(obj.material, (h, w), np.random.default_rng(obj.seed),
                      grain_angle_rad=obj.yaw_rad + math.pi / 2)
        sel = mask.astype(bool)
        img[sel] = tex[sel]
        labels[sel] = obj.object_id
        polys[obj.object_id] = poly
    for oid in polys:
        rows, cols = np.nonzero(labels == oid)
        if len(rows):
            # ground-truth centroid of the visible part, projected to the belt
            centroids[oid] = tuple(projector.pixels_to_belt([cols.mean(), rows.mean()]))
    return RenderedFrame(image=img, labels=labels, centroids_m=centroids, polygons_m=polys)


def random_objects(n: int, rng: np.random.Generator, *, x_range_m: tuple[float, float],
                   y_range_m: tuple[float, float], min_gap_m: float = 0.01,
                   materials: Sequence[str] = MATERIALS) -> list[SyntheticObject]:
    """``n`` non-overlapping pieces of 25–150 mm scattered over the given ranges."""
    out: list[SyntheticObject] = []
    placed: list[tuple[float, float, float]] = []
    tries = 0
    while len(out) < n and tries < 200 * n:
        tries += 1
        material = materials[int(rng.integers(len(materials)))]
        if material == 'stone':
            outline = blob(rng.uniform(0.02, 0.05), rng)
        else:
            outline = rectangle(rng.uniform(0.06, 0.15), rng.uniform(0.03, 0.06))
        radius = float(np.linalg.norm(outline, axis=1).max())
        x, y = rng.uniform(*x_range_m), rng.uniform(*y_range_m)
        if any(math.hypot(x - px, y - py) < radius + pr + min_gap_m for px, py, pr in placed):
            continue
        placed.append((x, y, radius))
        out.append(SyntheticObject(object_id=len(out) + 1, material=material, outline_m=outline,
                                   x_m=x, y_m=y, yaw_rad=float(rng.uniform(-math.pi, math.pi)),
                                   seed=int(rng.integers(2**31))))
    return out
