"""Camera model: pixel -> camera -> conveyor-frame coordinates for a camera above the belt.

Frames: the conveyor frame (x along travel, z up, belt top at z = 0, y = 0 on the centre line)
and the camera's optical frame (x right in the image, y down, z along the optical axis). A pixel
``(u, v)`` is the ray ``K^-1 [u, v, 1]`` in the optical frame; it is mapped to the conveyor frame
by ``conveyor_T_camera`` and cut with the plane ``z = plane_z_m`` (the belt top by default).
Lens distortion is not modelled: the simulator renders an ideal pinhole camera.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from raapwaste_perception.errors import PerceptionConfigError, require_range

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels and the image size."""

    fx: float
    fy: float
    cx: float
    cy: float
    width_px: int
    height_px: int

    def __post_init__(self) -> None:
        require_range('fx', self.fx, 1e-6, 1e7)
        require_range('fy', self.fy, 1e-6, 1e7)
        require_range('width_px', self.width_px, 1, 100_000)
        require_range('height_px', self.height_px, 1, 100_000)
        require_range('cx', self.cx, -1e5, 1e5)
        require_range('cy', self.cy, -1e5, 1e5)

    @classmethod
    def from_fov(cls, hfov_rad: float, width_px: int, height_px: int,
                 vfov_rad: float | None = None) -> CameraIntrinsics:
        """Intrinsics of an ideal camera from its horizontal (and optional vertical) FOV.

        Square pixels are assumed when ``vfov_rad`` is not given; the principal point is the
        image centre (pixel centres at integer coordinates, as in ``sensor_msgs/CameraInfo``).
        """
        require_range('hfov_rad', hfov_rad, 1e-3, math.pi - 1e-3)
        fx = 0.5 * width_px / math.tan(0.5 * hfov_rad)
        if vfov_rad is None:
            fy = fx
        else:
            require_range('vfov_rad', vfov_rad, 1e-3, math.pi - 1e-3)
            fy = 0.5 * height_px / math.tan(0.5 * vfov_rad)
        return cls(fx=fx, fy=fy, cx=(width_px - 1) / 2.0, cy=(height_px - 1) / 2.0,
                   width_px=int(width_px), height_px=int(height_px))

    @property
    def matrix(self) -> FloatArray:
        """The 3x3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def downward_camera_pose(x_m: float, y_m: float, z_m: float, yaw_rad: float = 0.0) -> FloatArray:
    """``conveyor_T_camera`` of a camera at ``(x, y, z)`` looking straight down at the belt.

    With ``yaw_rad = 0`` the image's u axis (right) points along +x (belt travel) and the
    image's v axis (down) along -y; ``yaw_rad`` turns the camera about the conveyor's z axis.
    """
    require_range('camera z_m', z_m, 1e-3, 100.0)
    base = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    t = np.eye(4)
    t[:3, :3] = rz @ base
    t[:3, 3] = (x_m, y_m, z_m)
    return t


class BeltProjector:
    """Maps pixels to the belt plane in the conveyor frame and back.

    Args:
        intrinsics: The camera's pinhole intrinsics.
        conveyor_T_camera: 4x4 pose of the optical frame in the conveyor frame.

    Raises:
        PerceptionConfigError: When the pose is not a rigid transform or the camera does not
            look down at the belt.
    """

    def __init__(self, intrinsics: CameraIntrinsics, conveyor_T_camera: ArrayLike) -> None:
        t = np.asarray(conveyor_T_camera, dtype=np.float64)
        if t.shape != (4, 4) or not np.all(np.isfinite(t)):
            raise PerceptionConfigError('conveyor_T_camera must be a finite 4x4 matrix')
        r = t[:3, :3]
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise PerceptionConfigError('conveyor_T_camera rotation must be orthonormal, det +1')
        if r[2, 2] >= -1e-6:
            raise PerceptionConfigError(
                f'camera optical axis must point down at the belt, got z component {r[2, 2]}')
        self.intrinsics = intrinsics
        self.conveyor_T_camera = t
        self._k_inv = np.linalg.inv(intrinsics.matrix)

    def pixels_to_belt(self, uv: ArrayLike, plane_z_m: float = 0.0) -> FloatArray:
        """Conveyor-frame ``(x, y)`` where each pixel's ray meets the plane ``z = plane_z_m``.

        Args:
            uv: ``(N, 2)`` pixel coordinates (u right, v down); ``(2,)`` is accepted too.
            plane_z_m: Height of the plane; raise it to an object's top to remove parallax.

        Returns:
            ``(N, 2)`` (or ``(2,)``) metres. Rays that do not meet the plane in front of the
            camera give NaN.
        """
        pts = np.asarray(uv, dtype=np.float64)
        single = pts.ndim == 1
        pts = pts.reshape(-1, 2)
        rays_c = self._k_inv @ np.vstack([pts.T, np.ones(len(pts))])
        r = self.conveyor_T_camera[:3, :3]
        origin = self.conveyor_T_camera[:3, 3]
        rays_w = r @ rays_c
        with np.errstate(divide='ignore', invalid='ignore'):
            s = (plane_z_m - origin[2]) / rays_w[2]
        s = np.where(s > 0, s, np.nan)
        xy = (origin[:2, None] + rays_w[:2] * s).T
        return xy[0] if single else xy

    def pixels_to_heights(self, uv: ArrayLike, depth_m: ArrayLike) -> FloatArray:
        """Conveyor-frame ``z`` of the points each pixel sees at ``depth_m``, the distance along
        the optical axis (a depth image's value, REP 118). ``uv``: ``(N, 2)``; NaN where the
        depth is not finite and positive."""
        pts = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        d = np.asarray(depth_m, dtype=np.float64).reshape(-1)
        rays_c = self._k_inv @ np.vstack([pts.T, np.ones(len(pts))])  # optical-axis z = 1
        z = self.conveyor_T_camera[2, :3] @ rays_c * d + self.conveyor_T_camera[2, 3]
        return np.where(np.isfinite(d) & (d > 0), z, np.nan)

    def belt_to_pixels(self, xyz: ArrayLike) -> FloatArray:
        """Pixel ``(u, v)`` of conveyor-frame points ``(N, 3)`` (or ``(N, 2)`` on z = 0)."""
        pts = np.asarray(xyz, dtype=np.float64)
        single = pts.ndim == 1
        pts = np.atleast_2d(pts)
        if pts.shape[1] == 2:
            pts = np.hstack([pts, np.zeros((len(pts), 1))])
        camera_T_conveyor = np.linalg.inv(self.conveyor_T_camera)
        pc = camera_T_conveyor[:3, :3] @ pts.T + camera_T_conveyor[:3, 3:4]
        with np.errstate(divide='ignore', invalid='ignore'):
            uvw = self.intrinsics.matrix @ pc
            uv = (uvw[:2] / np.where(pc[2] > 0, uvw[2], np.nan)).T
        return uv[0] if single else uv

    def metres_per_pixel(self, plane_z_m: float = 0.0) -> float:
        """Ground sampling distance at the image centre (mean of the two axes)."""
        c = np.array([self.intrinsics.cx, self.intrinsics.cy])
        p = self.pixels_to_belt(np.array([c, c + [1.0, 0.0], c + [0.0, 1.0]]), plane_z_m)
        return 0.5 * float(np.linalg.norm(p[1] - p[0]) + np.linalg.norm(p[2] - p[0]))


def belt_roi(projector: BeltProjector, half_width_m: float, plane_z_m: float = 0.0,
             ) -> NDArray[np.bool_]:
    """Boolean ``(H, W)`` mask of the pixels whose ray meets the belt, ``|y| <= half_width_m``.

    Keeps the floor and machinery beside the belt out of the segmentation: they do not move
    with the belt and would otherwise be found as large objects at the image border.
    """
    require_range('half_width_m', half_width_m, 1e-3, 100.0)
    k = projector.intrinsics
    uu, vv = np.meshgrid(np.arange(k.width_px, dtype=np.float64),
                         np.arange(k.height_px, dtype=np.float64))
    xy = projector.pixels_to_belt(np.stack([uu.ravel(), vv.ravel()], axis=1), plane_z_m)
    with np.errstate(invalid='ignore'):
        inside = np.abs(xy[:, 1]) <= half_width_m
    return inside.reshape(k.height_px, k.width_px)
