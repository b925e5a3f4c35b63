"""Planar polygon geometry shared by segmentation, projection checks and the grasp generator.

Polygons are ``(N, 2)`` float arrays of vertices in order (either winding), not closed (the
last vertex is not repeated). Units are whatever the caller uses (pixels or metres).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


class PolygonIssue(Enum):
    """Why a contour is not a usable simple polygon."""

    EMPTY = 'empty'
    """No vertices at all."""
    BAD_SHAPE = 'bad_shape'
    """The array is not ``(N, 2)`` (after squeezing OpenCV's ``(N, 1, 2)``)."""
    NON_FINITE = 'non_finite'
    """A coordinate is NaN or infinite."""
    TOO_FEW_POINTS = 'too_few_points'
    """Fewer than three distinct vertices."""
    DEGENERATE = 'degenerate'
    """Zero area: the vertices are collinear or coincide."""
    SELF_INTERSECTING = 'self_intersecting'
    """Two non-adjacent edges cross properly."""


@dataclass(frozen=True)
class RotatedRect:
    """A rectangle in the plane: centre, side lengths and the yaw of its longer side.

    Attributes:
        center: ``(x, y)`` of the centre.
        length: The longer side.
        width: The shorter side.
        yaw_rad: Direction of the longer side from +x, in ``(-pi/2, pi/2]`` (a rectangle is
            symmetric under a half turn, so this range holds every orientation once).
    """

    center: tuple[float, float]
    length: float
    width: float
    yaw_rad: float

    @property
    def area(self) -> float:
        return self.length * self.width


def as_points(contour: ArrayLike) -> tuple[FloatArray | None, PolygonIssue | None]:
    """Turn any contour-like input into an ``(N, 2)`` float array, or say why not.

    Accepts OpenCV's ``(N, 1, 2)`` layout. Never raises on bad data.
    """
    try:
        pts = np.asarray(contour, dtype=np.float64)
    except (TypeError, ValueError):
        return None, PolygonIssue.BAD_SHAPE
    if pts.size == 0:
        return None, PolygonIssue.EMPTY
    if pts.ndim == 3 and pts.shape[1] == 1:
        pts = pts[:, 0, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        return None, PolygonIssue.BAD_SHAPE
    if not np.all(np.isfinite(pts)):
        return None, PolygonIssue.NON_FINITE
    return pts, None


def signed_area(points: FloatArray) -> float:
    """Shoelace area, positive for counter-clockwise vertices (x right, y up)."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def centroid(points: FloatArray) -> tuple[float, float]:
    """Area centroid of a simple polygon; the vertex mean when its area is ~zero."""
    x, y = points[:, 0], points[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = 0.5 * float(cross.sum())
    if abs(a) < 1e-12 * max(1.0, float(np.ptp(points)) ** 2):
        return float(x.mean()), float(y.mean())
    cx = float(((x + xn) * cross).sum()) / (6.0 * a)
    cy = float(((y + yn) * cross).sum()) / (6.0 * a)
    return cx, cy


def _dedupe(points: FloatArray, tol: float) -> FloatArray:
    """Drop consecutive (cyclic) duplicate vertices closer than ``tol``."""
    step = np.linalg.norm(points - np.roll(points, 1, axis=0), axis=1)
    keep = step > tol
    if not keep.any():
        return points[:1]
    return points[keep]


def self_intersects(points: FloatArray) -> bool:
    """True when two non-adjacent edges of the closed polygon cross properly.

    Touching or collinear overlap (which OpenCV contours of one-pixel-wide parts produce) is
    not counted: only strict crossings make the outline ambiguous. O(N^2), vectorised.
    """
    n = len(points)
    if n < 4:
        return False
    a = points
    b = np.roll(points, -1, axis=0)
    d = b - a
    # orientation of the end points of edge j relative to edge i, for all pairs (i, j)
    rel_a = a[None, :, :] - a[:, None, :]
    rel_b = b[None, :, :] - a[:, None, :]
    o1 = d[:, None, 0] * rel_a[..., 1] - d[:, None, 1] * rel_a[..., 0]
    o2 = d[:, None, 0] * rel_b[..., 1] - d[:, None, 1] * rel_b[..., 0]
    s = np.sign(o1) * np.sign(o2)  # < 0: edge j's ends lie strictly on both sides of edge i
    crossing = (s < 0) & (s.T < 0)
    idx = np.arange(n)
    adjacent = (np.abs(idx[:, None] - idx[None, :]) <= 1) | (
        np.abs(idx[:, None] - idx[None, :]) == n - 1)
    return bool(np.any(crossing & ~adjacent))


def check_polygon(contour: ArrayLike, *, check_self_intersection: bool = True,
                  tol: float = 1e-9) -> tuple[FloatArray | None, PolygonIssue | None]:
    """Validate a contour as a simple polygon.

    Returns:
        ``(points, None)`` with consecutive duplicates removed, or ``(None, issue)``.
    """
    pts, issue = as_points(contour)
    if pts is None:
        return None, issue
    pts = _dedupe(pts, tol)
    if len(np.unique(pts, axis=0)) < 3:
        return None, PolygonIssue.TOO_FEW_POINTS
    # crossing first: a symmetric bow-tie has zero net area but is a crossing, not a line
    if check_self_intersection and self_intersects(pts):
        return None, PolygonIssue.SELF_INTERSECTING
    scale = max(float(np.ptp(pts[:, 0])), float(np.ptp(pts[:, 1])), tol)
    if abs(signed_area(pts)) <= 1e-9 * scale * scale:
        return None, PolygonIssue.DEGENERATE
    return pts, None


def convex_hull(points: FloatArray) -> FloatArray:
    """Convex hull with OpenCV (``cv2.convexHull``) as an ``(M, 2)`` float64 array."""
    # indices rather than points: OpenCV works in float32, the caller's values stay float64
    origin = points.min(axis=0)
    idx = cv2.convexHull((points - origin).astype(np.float32), returnPoints=False)
    return points[idx[:, 0]]


def min_area_rect(hull: FloatArray) -> RotatedRect:
    """Minimum-area bounding rectangle of a convex polygon by rotating calipers.

    The optimal rectangle has one side collinear with a hull edge (Freeman & Shapira 1975), so
    it is enough to try each edge direction: project the hull onto the edge and its normal and
    keep the direction with the smallest extent product.

    Args:
        hull: Convex polygon, ``(M, 2)``, M >= 3, non-degenerate.
    """
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.linalg.norm(edges, axis=1)
    edges = edges[lengths > 0]
    u = edges / np.linalg.norm(edges, axis=1)[:, None]      # (E, 2) edge directions
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)                # their normals
    pu = hull @ u.T                                          # (M, E) projections
    pv = hull @ v.T
    lo_u, hi_u = pu.min(axis=0), pu.max(axis=0)
    lo_v, hi_v = pv.min(axis=0), pv.max(axis=0)
    areas = (hi_u - lo_u) * (hi_v - lo_v)
    k = int(np.argmin(areas))
    su, sv = hi_u[k] - lo_u[k], hi_v[k] - lo_v[k]
    mid_u, mid_v = 0.5 * (hi_u[k] + lo_u[k]), 0.5 * (hi_v[k] + lo_v[k])
    center = mid_u * u[k] + mid_v * v[k]
    axis = u[k] if su >= sv else v[k]
    yaw = float(np.arctan2(axis[1], axis[0]))
    return RotatedRect(center=(float(center[0]), float(center[1])), length=float(max(su, sv)),
                       width=float(min(su, sv)), yaw_rad=wrap_half_turn(yaw))


def wrap_half_turn(angle_rad: float) -> float:
    """Map an axis direction (defined modulo pi) into ``(-pi/2, pi/2]``."""
    a = (angle_rad + np.pi / 2) % np.pi - np.pi / 2  # [-pi/2, pi/2)
    if a <= -np.pi / 2 + 1e-12:
        a += np.pi
    return float(a)


def point_in_polygon(points: FloatArray, xy: tuple[float, float]) -> bool:
    """True when ``xy`` lies inside or on the polygon (``cv2.pointPolygonTest``)."""
    # OpenCV wants float32; shift to the first vertex so metre-scale values keep precision
    origin = points[0]
    poly = (points - origin).astype(np.float32)
    q = (float(xy[0] - origin[0]), float(xy[1] - origin[1]))
    return cv2.pointPolygonTest(poly, q, False) >= 0


def interior_point(points: FloatArray, cells: int = 64) -> tuple[float, float]:
    """The point of the polygon farthest from its outline (pole of inaccessibility).

    Rasterises the polygon on a ``cells``-wide grid and takes the distance transform's maximum:
    a suction cup placed there has the most surface around it, even on concave shapes whose
    centroid lies outside.
    """
    lo = points.min(axis=0)
    span = float(max(np.ptp(points[:, 0]), np.ptp(points[:, 1]), 1e-12))
    scale = (cells - 1) / span
    grid = np.round((points - lo) * scale).astype(np.int32) + 1
    size = int(grid.max()) + 2
    mask = np.zeros((size, size), np.uint8)
    cv2.fillPoly(mask, [grid], 1)
    dist = cv2.distanceTransform(mask, cv2.DIST_L2, 3)
    r, c = np.unravel_index(int(np.argmax(dist)), dist.shape)
    return float((c - 1) / scale + lo[0]), float((r - 1) / scale + lo[1])
