"""A camera above the belt, rendered with pybullet's TinyRenderer.

Geometry (pure, computed in ``__init__``): ``conveyor_T_camera`` is the optical frame (z along
the view, x to the image right, y to the image bottom); by default it looks straight down with
image-top = +x (downstream) and image-right = -y (see :class:`CameraConfig`).
Intrinsics follow ROS/OpenCV: pixel centres at integer coordinates,
``cx = (width - 1) / 2``; fx = fy (square pixels, as the OpenGL projection renders them).

Rendering costs tens of milliseconds a frame (software rasteriser), so the world renders at
``rate_hz`` of sim time, not every step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from raapwaste_sim.config import CameraConfig

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class CameraIntrinsics:
    """CameraInfo-like pinhole model (no distortion), pixels."""

    width_px: int
    height_px: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def k(self) -> tuple[float, ...]:
        """Row-major 3x3 camera matrix, as sensor_msgs/CameraInfo.k."""
        return (self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class CameraFrame:
    """One rendered frame.

    Attributes:
        stamp_s: Sim time of the render.
        rgb: (H, W, 3) uint8.
        segmentation: (H, W) int32 ground truth: the sim object id per pixel, -1 for anything
            that is not a CDW object (belt, bins, robot, background).
        depth_m: (H, W) float32 distance along the optical axis.
    """

    stamp_s: float
    rgb: NDArray[np.uint8]
    segmentation: NDArray[np.int32]
    depth_m: NDArray[np.float32]


class BeltCamera:
    """A downward camera: intrinsics, extrinsics and the render call.

    Args:
        config: Position, resolution, field of view, clipping planes, rate.
    """

    def __init__(self, config: CameraConfig) -> None:
        self._config = c = config
        fx = (c.width_px / 2.0) / math.tan(c.horizontal_fov_rad / 2.0)
        self._intrinsics = CameraIntrinsics(c.width_px, c.height_px, fx, fx,
                                            (c.width_px - 1) / 2.0, (c.height_px - 1) / 2.0)
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler('xyz', [c.roll_rad, c.pitch_rad, c.yaw_rad]).as_matrix()
        T[:3, 3] = (c.x_m, c.y_m, c.z_m)
        self._conveyor_T_camera = T
        eye = T[:3, 3]
        self._view = pybullet.computeViewMatrix(
            cameraEyePosition=eye.tolist(), cameraTargetPosition=(eye + T[:3, 2]).tolist(),
            cameraUpVector=(-T[:3, 1]).tolist())
        fov_vertical = 2.0 * math.atan((c.height_px / 2.0) / fx)
        self._projection = pybullet.computeProjectionMatrixFOV(
            fov=math.degrees(fov_vertical), aspect=c.width_px / c.height_px, nearVal=c.near_m,
            farVal=c.far_m)

    @property
    def config(self) -> CameraConfig:
        return self._config

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    @property
    def conveyor_T_camera(self) -> FloatArray:
        """Pose of the optical frame in the conveyor frame."""
        return self._conveyor_T_camera.copy()

    def belt_x_range_m(self) -> tuple[float, float]:
        """The x interval of the belt surface (z = 0) the image covers (on y = camera y)."""
        k = self._intrinsics
        corners = np.array([[u, v] for u in (0.0, k.width_px - 1.0)
                            for v in (0.0, k.height_px - 1.0)])
        xs = self.pixels_to_belt(corners)[:, 0]
        return float(xs.min()), float(xs.max())

    def pixels_to_belt(self, uv: FloatArray) -> FloatArray:
        """Conveyor-frame (x, y) where the rays of (N, 2) pixels meet the belt plane z = 0."""
        k = self._intrinsics
        rays = np.column_stack([(uv[:, 0] - k.cx) / k.fx, (uv[:, 1] - k.cy) / k.fy,
                                np.ones(len(uv))]) @ self._conveyor_T_camera[:3, :3].T
        origin = self._conveyor_T_camera[:3, 3]
        scale = -origin[2] / rays[:, 2]
        return origin[:2] + rays[:, :2] * scale[:, None]

    def project(self, points_m: FloatArray) -> FloatArray:
        """Pixel coordinates (u, v) of (N, 3) conveyor-frame points."""
        camera_T_conveyor = np.linalg.inv(self._conveyor_T_camera)
        p = points_m @ camera_T_conveyor[:3, :3].T + camera_T_conveyor[:3, 3]
        k = self._intrinsics
        return np.column_stack([k.fx * p[:, 0] / p[:, 2] + k.cx, k.fy * p[:, 1] / p[:, 2] + k.cy])

    def render(self, client: Any, stamp_s: float,
               body_to_object: Mapping[int, int]) -> CameraFrame:
        """Render RGB, segmentation and depth with the TinyRenderer.

        Args:
            client: A connected ``BulletClient``.
            stamp_s: Sim time to stamp the frame with.
            body_to_object: pybullet body unique id → sim object id.
        """
        c = self._config
        _, _, rgba, depth, seg = client.getCameraImage(
            c.width_px, c.height_px, viewMatrix=self._view, projectionMatrix=self._projection,
            renderer=pybullet.ER_TINY_RENDERER)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(c.height_px, c.width_px, 4)[:, :, :3]
        body_ids = np.asarray(seg, dtype=np.int32).reshape(c.height_px, c.width_px)
        lookup = np.full(max(body_to_object.keys(), default=0) + 2, -1, dtype=np.int32)
        for body, object_id in body_to_object.items():
            lookup[body] = object_id
        clipped = np.where((body_ids >= 0) & (body_ids < lookup.shape[0] - 1), body_ids, -1)
        segmentation = lookup[clipped]  # index -1 hits the padding entry, which is -1
        buffer = np.asarray(depth, dtype=np.float32).reshape(c.height_px, c.width_px)
        depth_m = (c.far_m * c.near_m / (c.far_m - (c.far_m - c.near_m) * buffer)).astype(
            np.float32)
        return CameraFrame(stamp_s, np.ascontiguousarray(rgb), segmentation, depth_m)
