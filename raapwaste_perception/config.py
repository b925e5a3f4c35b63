"""Reading ``config/perception.yaml`` and ``config/grasp_generator.yaml`` into frozen configs.

The ROS nodes declare the same names as parameters; this module maps a flat
``{name: value}`` dict (from YAML or from the node's parameters) onto the library's configs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from raapwaste_perception.errors import PerceptionConfigError
from raapwaste_perception.grasp import GraspConfig, GripperKind
from raapwaste_perception.projection import CameraIntrinsics, downward_camera_pose
from raapwaste_perception.segmentation import SegmenterConfig
from raapwaste_perception.tracking import TrackerConfig

_SEG_FIELDS = ('diff_threshold', 'dark_threshold', 'blur_px', 'open_px', 'close_px',
               'min_area_px', 'max_area_fraction', 'split_touching', 'peak_ratio', 'min_peak_px',
               'border_margin_px')


@dataclass(frozen=True)
class PerceptionSettings:
    """Everything ``raapwaste-perception`` is configured with."""

    intrinsics: CameraIntrinsics
    conveyor_T_camera: np.ndarray
    plane_z_m: float
    segmenter: SegmenterConfig
    background_history: int
    tracker: TrackerConfig
    model_path: str
    min_confidence: float


def read_ros_params(path: Path, node_name: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``node_name`` in a ROS parameter file.

    Raises:
        PerceptionConfigError: When the file or the node's section is missing.
    """
    try:
        doc = yaml.safe_load(Path(path).read_text())
        return dict(doc[node_name]['ros__parameters'])
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise PerceptionConfigError(f'{path}: no ros__parameters for {node_name}') from exc


def _get(p: Mapping[str, Any], name: str) -> Any:
    if name not in p:
        raise PerceptionConfigError(f'parameter {name} is missing')
    return p[name]


def perception_settings(p: Mapping[str, Any]) -> PerceptionSettings:
    """Build the settings from a flat parameter dict (names as in ``perception.yaml``)."""
    w, h = int(_get(p, 'camera.width_px')), int(_get(p, 'camera.height_px'))
    if float(p.get('camera.fx', 0.0)) > 0:
        intr = CameraIntrinsics(fx=float(p['camera.fx']), fy=float(p['camera.fy']),
                                cx=float(p['camera.cx']), cy=float(p['camera.cy']),
                                width_px=w, height_px=h)
    else:
        intr = CameraIntrinsics.from_fov(float(_get(p, 'camera.hfov_rad')), w, h)
    pose = downward_camera_pose(float(_get(p, 'camera.x_m')), float(_get(p, 'camera.y_m')),
                                float(_get(p, 'camera.z_m')), float(p.get('camera.yaw_rad', 0)))
    seg = SegmenterConfig(**{f: p[f'segmentation.{f}'] for f in _SEG_FIELDS
                             if f'segmentation.{f}' in p})
    trk = TrackerConfig(speed_mps=float(_get(p, 'tracking.speed_mps')),
                        gate_m=float(p.get('tracking.gate_m', 0.04)),
                        max_missed_frames=int(p.get('tracking.max_missed_frames', 3)),
                        exit_x_m=float(p.get('tracking.exit_x_m', float('inf'))))
    return PerceptionSettings(intrinsics=intr, conveyor_T_camera=pose,
                              plane_z_m=float(p.get('projection_plane_z_m', 0.0)), segmenter=seg,
                              background_history=int(p.get('segmentation.background_history', 15)),
                              tracker=trk, model_path=str(p.get('classifier.model_path', '')),
                              min_confidence=float(p.get('classifier.min_confidence', 0.6)))


def grasp_config(p: Mapping[str, Any]) -> GraspConfig:
    """Build the grasp config from a flat parameter dict (names as in the YAML)."""
    kind = str(p.get('gripper', 'two_finger'))
    try:
        gripper = GripperKind(kind)
    except ValueError as exc:
        raise PerceptionConfigError(
            f'gripper must be one of {[g.value for g in GripperKind]}, got {kind!r}') from exc
    bins = {k.split('.', 1)[1]: str(v) for k, v in p.items() if k.startswith('bins.')}
    return GraspConfig(gripper=gripper, max_opening_m=float(p.get('max_opening_m', 0.085)),
                       finger_clearance_m=float(p.get('finger_clearance_m', 0.0)),
                       min_size_m=float(p.get('min_size_m', 0.025)),
                       vacuum_height_m=float(p.get('vacuum_height_m', 0.02)),
                       finger_height_m=float(p.get('finger_height_m', 0.015)),
                       material_bins=bins or GraspConfig().material_bins,
                       default_bin=str(p.get('default_bin', 'bin_reject')))
