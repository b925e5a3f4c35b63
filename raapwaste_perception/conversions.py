"""Messages <-> the perception library's plain types. The only module besides the nodes that
imports ROS message packages.

- ``sensor_msgs/Image`` (rgb8, bgr8, rgba8, bgra8; any ``step`` >= a row) -> BGR ``uint8``
  array, the library's convention; bad frames raise :class:`ImageError` with an
  :class:`ImageIssue`.
- ``sensor_msgs/CameraInfo`` -> :class:`CameraIntrinsics` (K only: the simulator's camera is
  an ideal pinhole).
- :class:`Detection` <-> ``raapwaste_msgs/DetectedObject(Array)``.
- :class:`GraspCandidate` -> ``raapwaste_msgs/GraspCandidate(Array)``; the tool's z axis points
  down (rotation ``Rz(yaw) Rx(pi)`` in the conveyor frame).
- Counters -> ``diagnostic_msgs/DiagnosticArray``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Point32, Polygon, Pose, Quaternion, Vector3
from numpy.typing import NDArray
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from raapwaste_msgs.msg import DetectedObject, DetectedObjectArray, GraspCandidateArray
from raapwaste_msgs.msg import GraspCandidate as GraspCandidateMsg
from raapwaste_perception.errors import ImageError, ImageIssue, PerceptionConfigError
from raapwaste_perception.grasp import GraspCandidate, GripperKind
from raapwaste_perception.pipeline import Detection
from raapwaste_perception.projection import CameraIntrinsics
from raapwaste_robots.materials import Material
from raapwaste_runtime.stamps import s_to_time, time_to_s

CONVEYOR_FRAME = 'conveyor'

# encoding -> (channels, channel order to get B, G, R)
_ENCODINGS: Mapping[str, tuple[int, tuple[int, int, int]]] = {
    'bgr8': (3, (0, 1, 2)), 'rgb8': (3, (2, 1, 0)),
    'bgra8': (4, (0, 1, 2)), 'rgba8': (4, (2, 1, 0)),
}
_GRIPPER_TYPES = {GripperKind.VACUUM: GraspCandidateMsg.GRIPPER_VACUUM,
                  GripperKind.FINGER: GraspCandidateMsg.GRIPPER_FINGER}


def image_to_bgr(msg: Image) -> NDArray[np.uint8]:
    """The image as a contiguous ``(H, W, 3)`` BGR array (a copy; padding bytes dropped).

    Raises:
        ImageError: Empty, unsupported encoding, or ``step``/``data`` too short for the size.
    """
    enc = _ENCODINGS.get(str(msg.encoding).lower())
    if enc is None:
        _refuse_empty(msg, 'image')
        raise ImageError(ImageIssue.UNSUPPORTED_ENCODING,
                         f'encoding {msg.encoding!r} not supported; use one of '
                         f'{sorted(_ENCODINGS)}')
    channels, order = enc
    h, w = int(msg.height), int(msg.width)
    rows = _pixel_rows(msg, channels, 'image').reshape(h, w, channels)
    return np.ascontiguousarray(rows[:, :, list(order)])


def _refuse_empty(msg: Image, what: str) -> None:
    if int(msg.height) == 0 or int(msg.width) == 0 or len(msg.data) == 0:
        raise ImageError(ImageIssue.EMPTY, f'empty {what}: {msg.width}x{msg.height}, '
                         f'{len(msg.data)} bytes')


def _pixel_rows(msg: Image, bytes_per_px: int, what: str) -> NDArray[np.uint8]:
    """The ``(H, W * bytes_per_px)`` pixel bytes of ``msg``, row padding dropped (a view of
    its buffer, no copy).

    Raises:
        ImageError: Empty, or ``step``/``data`` too short for the size.
    """
    _refuse_empty(msg, what)
    h, w = int(msg.height), int(msg.width)
    step = int(msg.step)
    if step < w * bytes_per_px or len(msg.data) < h * step:
        raise ImageError(ImageIssue.TRUNCATED,
                         f'{w}x{h} {msg.encoding} needs step >= {w * bytes_per_px} and '
                         f'{h * step} bytes, got step {step} and {len(msg.data)} bytes')
    # rclpy stores uint8[] as array.array: a buffer, read without a copy
    buf = np.frombuffer(memoryview(msg.data).cast('B'), dtype=np.uint8, count=h * step)
    return buf.reshape(h, step)[:, :w * bytes_per_px]


def depth_to_metres(msg: Image) -> NDArray[np.float32]:
    """A depth image (REP 118: ``32FC1`` in metres, or ``16UC1`` in millimetres) as a
    contiguous ``(H, W)`` float32 array of metres; 0 and NaN stay "unknown".

    Raises:
        ImageError: Empty, another encoding, or ``step``/``data`` too short for the size.
    """
    kinds = {'32fc1': (np.dtype(np.float32), 1.0), '16uc1': (np.dtype(np.uint16), 1e-3)}
    kind = kinds.get(str(msg.encoding).lower())
    if kind is None:
        _refuse_empty(msg, 'depth image')
        raise ImageError(ImageIssue.UNSUPPORTED_ENCODING,
                         f'depth encoding {msg.encoding!r} not supported; use 32FC1 or 16UC1')
    dtype, scale = kind
    dtype = dtype.newbyteorder('>' if msg.is_bigendian else '<')
    rows = _pixel_rows(msg, dtype.itemsize, 'depth image').copy().view(dtype)
    return np.ascontiguousarray(rows.astype(np.float32) * np.float32(scale))


def bgr_to_image(image: NDArray[np.uint8], stamp_s: float, frame_id: str = 'camera',
                 encoding: str = 'rgb8') -> Image:
    """An ``Image`` of a BGR array (for tests, tools and the simulator side)."""
    enc = _ENCODINGS.get(encoding)
    if enc is None or enc[0] != 3:
        raise PerceptionConfigError(f'encoding must be rgb8 or bgr8, got {encoding!r}')
    data = np.ascontiguousarray(image[:, :, list(enc[1])])
    h, w = data.shape[:2]
    return Image(header=Header(stamp=s_to_time(stamp_s), frame_id=frame_id), height=h,
                 width=w, encoding=encoding, is_bigendian=0, step=w * 3, data=data.tobytes())


def intrinsics_from_camera_info(msg: CameraInfo) -> CameraIntrinsics:
    """Pinhole intrinsics from ``K`` and the image size.

    Raises:
        PerceptionConfigError: When K is zero (uncalibrated) or the size is zero.
    """
    k = [float(v) for v in msg.k]
    if len(k) != 9 or k[0] <= 0.0 or k[4] <= 0.0:
        raise PerceptionConfigError(f'CameraInfo.k is not a calibrated camera matrix: {k}')
    return CameraIntrinsics(fx=k[0], fy=k[4], cx=k[2], cy=k[5], width_px=int(msg.width),
                            height_px=int(msg.height))


def detection_to_msg(det: Detection) -> DetectedObject:
    """One detection as a ``DetectedObject`` in the conveyor frame."""
    contour = Polygon(points=[Point32(x=float(x), y=float(y), z=0.0) for x, y in det.contour_m])
    return DetectedObject(
        header=Header(stamp=s_to_time(det.stamp_s), frame_id=CONVEYOR_FRAME),
        id=int(det.object_id), material=det.material.value,
        confidence=float(det.confidence), contour=contour,
        centroid=Point(x=float(det.centroid_m[0]), y=float(det.centroid_m[1]), z=0.0),
        height_m=float(det.height_m),
        conveyor_velocity=Vector3(x=float(det.velocity_mps[0]), y=float(det.velocity_mps[1]),
                                  z=0.0))


def detections_to_msg(detections: Iterable[Detection], stamp_s: float) -> DetectedObjectArray:
    """All detections of one frame, stamped with the frame's time."""
    return DetectedObjectArray(header=Header(stamp=s_to_time(stamp_s), frame_id=CONVEYOR_FRAME),
                               objects=[detection_to_msg(d) for d in detections])


def material_from_msg(name: str) -> Material:
    """The material of a message string; anything not known is ``UNKNOWN``."""
    try:
        return Material(str(name).strip().lower())
    except ValueError:
        return Material.UNKNOWN


def detection_from_msg(msg: DetectedObject) -> Detection:
    """A library :class:`Detection` (what the grasp generator reads) from a message.

    Never raises: a bad contour or stamp is carried through and refused by the generator.
    """
    contour = np.array([[p.x, p.y] for p in msg.contour.points], dtype=np.float64).reshape(-1, 2)
    contour.setflags(write=False)
    material = material_from_msg(msg.material)
    return Detection(object_id=int(msg.id), material=material, label=material.value,
                     confidence=float(msg.confidence), contour_m=contour,
                     centroid_m=(float(msg.centroid.x), float(msg.centroid.y)),
                     stamp_s=time_to_s(msg.header.stamp),
                     velocity_mps=(float(msg.conveyor_velocity.x),
                                   float(msg.conveyor_velocity.y)),
                     height_m=float(msg.height_m))


def tool_down_quaternion(yaw_rad: float) -> Quaternion:
    """Orientation ``Rz(yaw) Rx(pi)``: tool z down, tool x along ``yaw`` on the belt."""
    # Rx(pi) is (x, y, z, w) = (1, 0, 0, 0); Rz(yaw) * Rx(pi) in closed form
    h = 0.5 * yaw_rad
    return Quaternion(x=math.cos(h), y=math.sin(h), z=0.0, w=0.0)


def grasp_to_msg(grasp: GraspCandidate,
                 velocity_mps: Sequence[float] = (0.0, 0.0)) -> GraspCandidateMsg:
    """One grasp candidate as a message; ``velocity_mps`` is the detection's belt velocity."""
    x, y, z = grasp.position_m
    return GraspCandidateMsg(
        header=Header(stamp=s_to_time(grasp.stamp_s), frame_id=CONVEYOR_FRAME),
        object_id=int(grasp.object_id), material=grasp.material.value,
        gripper_type=_GRIPPER_TYPES[grasp.gripper],
        pose=Pose(position=Point(x=float(x), y=float(y), z=float(z)),
                  orientation=tool_down_quaternion(grasp.yaw_rad)),
        opening_width_m=float(grasp.opening_m), target_bin=grasp.target_bin,
        conveyor_velocity=Vector3(x=float(velocity_mps[0]), y=float(velocity_mps[1]), z=0.0))


def grasps_to_msg(grasps: Iterable[GraspCandidate], header: Header,
                  velocities: Mapping[int, Sequence[float]]) -> GraspCandidateArray:
    """The candidates of one detection update, with each object's belt velocity."""
    return GraspCandidateArray(header=Header(stamp=header.stamp, frame_id=CONVEYOR_FRAME),
                               candidates=[grasp_to_msg(g, velocities.get(g.object_id,
                                                                          (0.0, 0.0)))
                                           for g in grasps])


def diagnostics_msg(name: str, stamp: Time, message: str, values: Mapping[str, object],
                    warn: bool = False, hardware_id: str = '') -> DiagnosticArray:
    """One status (OK, or WARN when ``warn``) with ``values`` as key/value strings."""
    level = DiagnosticStatus.WARN if warn else DiagnosticStatus.OK
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                              values=[KeyValue(key=str(k), value=str(v))
                                      for k, v in values.items()])
    return DiagnosticArray(header=Header(stamp=stamp), status=[status])
