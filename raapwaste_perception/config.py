"""Reading ``config/perception.yaml`` and ``config/grasp_generator.yaml`` into frozen configs.

The ROS nodes declare the parameters listed in :data:`PERCEPTION_PARAMS` and
:data:`GRASP_PARAMS` (name, default, description, range; pure data, no rclpy); this module maps
a flat ``{name: value}`` dict (from YAML or from the node's parameters) onto the library's
configs. The defaults describe the simulator's camera (``raapwaste_sim.config.CameraConfig``:
1 m above the belt at x = -1.2 m, 40 deg vertical field of view, image top = downstream).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from raapwaste_perception.errors import PerceptionConfigError
from raapwaste_perception.grasp import DEFAULT_MATERIAL_BINS, GraspConfig, GripperKind
from raapwaste_perception.materials import DEFAULT_LABEL_MAP
from raapwaste_perception.projection import CameraIntrinsics, downward_camera_pose
from raapwaste_perception.segmentation import SegmenterConfig
from raapwaste_perception.tracking import TrackerConfig
from raapwaste_robots.config import RobotConfigError
from raapwaste_robots.loader import load_gripper
from raapwaste_robots.materials import Material, parse_material
from raapwaste_runtime.parameters import ParamSpec

_SEG_FIELDS = ('work_scale', 'normalise', 'diff_threshold', 'dark_threshold',
               'texture_threshold', 'texture_window_px', 'texture_blur_px', 'texture_max_rise',
               'dark_close_px', 'belt_step', 'blur_px', 'open_px',
               'close_px', 'min_area_px', 'max_area_fraction', 'split_touching', 'split_ratio',
               'min_peak_px', 'border_margin_px')


@dataclass(frozen=True)
class PerceptionSettings:
    """Everything ``raapwaste-perception`` is configured with."""

    intrinsics: CameraIntrinsics
    conveyor_T_camera: np.ndarray
    plane_z_m: float
    segmenter: SegmenterConfig
    tracker: TrackerConfig
    model_path: str
    min_confidence: float
    belt_half_width_m: float = 0.3
    label_map: Mapping[str, Material] = field(default_factory=lambda: dict(DEFAULT_LABEL_MAP))


def parse_label_map(entries: Sequence[str]) -> dict[str, Material]:
    """``['concrete=stone', ...]`` -> ``{'concrete': Material.STONE, ...}``.

    Raises:
        PerceptionConfigError: On an entry that is not ``label=material`` or names a material
            the cell does not sort.
    """
    out: dict[str, Material] = {}
    for entry in entries:
        label, sep, material = str(entry).partition('=')
        if not sep or not label.strip():
            raise PerceptionConfigError(
                f'classifier.label_map entry {entry!r} is not label=material')
        try:
            out[label.strip().lower()] = parse_material(material)
        except ValueError as exc:
            raise PerceptionConfigError(f'classifier.label_map entry {entry!r}: {exc}') from exc
    return out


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


def segmenter_config(p: Mapping[str, Any]) -> SegmenterConfig:
    """The segmenter's config from the ``segmentation.*`` entries of a flat parameter dict
    (absent ones keep :class:`SegmenterConfig`'s defaults)."""
    return SegmenterConfig(**{f: p[f'segmentation.{f}'] for f in _SEG_FIELDS
                              if f'segmentation.{f}' in p})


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
    seg = segmenter_config(p)
    trk = TrackerConfig(speed_mps=float(_get(p, 'tracking.speed_mps')),
                        gate_m=float(p.get('tracking.gate_m', 0.04)),
                        max_missed_frames=int(p.get('tracking.max_missed_frames', 3)),
                        exit_x_m=float(p.get('tracking.exit_x_m', float('inf'))))
    return PerceptionSettings(intrinsics=intr, conveyor_T_camera=pose,
                              plane_z_m=float(p.get('projection_plane_z_m', 0.0)), segmenter=seg,
                              tracker=trk, model_path=str(p.get('classifier.model_path', '')),
                              min_confidence=float(p.get('classifier.min_confidence', 0.6)),
                              belt_half_width_m=0.5 * float(p.get('belt.width_m', 0.6)),
                              label_map=parse_label_map(p.get(
                                  'classifier.label_map', DEFAULT_LABEL_ENTRIES)))


def grasp_config(p: Mapping[str, Any], config_dir: Path | str | None = None) -> GraspConfig:
    """Build the grasp config from a flat parameter dict (names as in the YAML); the finger
    gripper's geometry comes from its model in ``<config_dir>/robots/grippers.yaml``, the one
    source the scheduler and the sim read too."""
    kind = str(p.get('gripper', 'finger'))
    try:
        gripper = GripperKind(kind)
    except ValueError as exc:
        raise PerceptionConfigError(
            f'gripper must be one of {[g.value for g in GripperKind]}, got {kind!r}') from exc
    finger = None
    if gripper is GripperKind.FINGER:
        try:
            finger = load_gripper(kind, config_dir)
        except RobotConfigError as exc:
            raise PerceptionConfigError(f'gripper {kind!r}: {exc}') from exc
    # the cell's map (config/cell.yaml, cell.material_bins.*) is the one source of truth;
    # bins.* is kept for parameter files written before it existed
    bins = {k.rsplit('.', 1)[1]: str(v) for k, v in p.items()
            if k.startswith(('bins.', 'cell.material_bins.'))}
    return GraspConfig(gripper=gripper, finger=finger,
                       min_size_m=float(p.get('min_size_m', 0.025)),
                       vacuum_height_m=float(p.get('vacuum_height_m', 0.02)),
                       vacuum_press_m=float(p.get('vacuum_press_m', 0.004)),
                       material_bins=bins or dict(DEFAULT_MATERIAL_BINS),
                       default_bin=str(p.get('default_bin', 'bin_reject')))


DEFAULT_MODEL = 'default'
"""``classifier.model_path`` value naming the model shipped in ``raapwaste_perception/data``."""
NO_MODEL = 'none'
"""``classifier.model_path`` value that turns classification off (every object 'unknown')."""

DEFAULT_LABEL_ENTRIES: tuple[str, ...] = tuple(f'{k}={v.value}'
                                              for k, v in DEFAULT_LABEL_MAP.items())
"""``classifier.label_map``'s default: the sim's own materials and the real CDW classes."""

PERCEPTION_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec('camera.width_px', 640, 'Image width the camera is calibrated for, px; frames '
              'of another size are refused.', 1, 100_000),
    ParamSpec('camera.height_px', 480, 'Image height, px.', 1, 100_000),
    ParamSpec('camera.hfov_rad', 0.9036, 'Horizontal field of view, used when camera.fx = 0 '
              'and no CameraInfo has arrived, rad.', 1e-3, 3.14),
    ParamSpec('camera.fx', 0.0, 'Focal length in x, px (0 = from hfov_rad).', 0.0, 1e7),
    ParamSpec('camera.fy', 0.0, 'Focal length in y, px.', 0.0, 1e7),
    ParamSpec('camera.cx', 0.0, 'Principal point u, px.', -1e5, 1e5),
    ParamSpec('camera.cy', 0.0, 'Principal point v, px.', -1e5, 1e5),
    ParamSpec('camera.use_camera_info', True, 'Take the intrinsics from /camera/camera_info '
              'once it arrives (else only from the parameters).'),
    ParamSpec('camera.reliable', False, 'Subscribe /camera/image_raw RELIABLE, so frames a '
              'stalled node missed are sent again (needs a reliable publisher: raapwaste '
              'replay offers one); false: best effort, which matches every camera publisher.'),
    ParamSpec('camera.depth', True, 'Subscribe /camera/depth/image_raw (REP 118, registered to '
              'the colour image) for the pieces\' heights; false, or a camera without depth: '
              'heights unknown (0), and a vacuum cup goes to vacuum_height_m.'),
    ParamSpec('camera.queue_depth', 30, 'Frames the image subscription holds while the node '
              'is busy; older ones are dropped (and counted as frames_lost).', 1, 1000),
    ParamSpec('camera.x_m', -1.2, 'Optical centre x in the conveyor frame, m.', -100.0, 100.0),
    ParamSpec('camera.y_m', 0.0, 'Optical centre y in the conveyor frame, m.', -100.0, 100.0),
    ParamSpec('camera.z_m', 1.0, 'Optical centre height above the belt top, m.', 0.01, 100.0),
    ParamSpec('camera.yaw_rad', -1.5707963267948966, 'Camera rotation about z; 0: image u '
              'along +x, v along -y; -pi/2: image top = downstream (+x), u along -y, rad.',
              -6.3, 6.3),
    ParamSpec('projection_plane_z_m', 0.012, 'Height of the plane outlines and centroids are '
              'projected onto: about the pieces\' mean centre height, which removes most '
              'parallax, m.', -1.0, 1.0),
    ParamSpec('belt.width_m', 0.6, 'Belt width; pixels beside it are never objects, m.',
              0.01, 100.0),
    ParamSpec('segmentation.work_scale', 1.0, 'The frame is resized by this factor before '
              'segmenting; sizes below are pixels of the resized image.', 0.05, 1.0),
    ParamSpec('segmentation.normalise', True, "Scale each channel so the belt's median "
              'colour becomes a fixed grey first (colour constancy: thresholds hold under '
              'another light or white balance).'),
    ParamSpec('segmentation.texture_threshold', 0.0, 'Local contrast (grey standard deviation '
              "over the local mean grey), as a multiple of the belt's median, that counts as "
              'object (0 = off); finds dark pieces on a dark belt.', 0.0, 100.0),
    ParamSpec('segmentation.texture_window_px', 5, 'Window of the local contrast, px (odd).',
              1, 101),
    ParamSpec('segmentation.texture_blur_px', 9, 'Smoothing of the local contrast, px (odd).',
              1, 101),
    ParamSpec('segmentation.texture_max_rise', 3.0, "Grey levels above the belt's, over the "
              'texture window, beyond which texture does not count: the cue is for dark '
              'pieces, not for a lighter patch of belt or the edge of a bright piece.',
              0.0, 255.0),
    ParamSpec('segmentation.belt_step', 0, 'Follow the belt with a running median of the '
              'frames, moved by at most this many grey levels a frame: the belt\'s streaks '
              'and the falloff of the light become its model (0 = each frame\'s own median '
              'colour).', 0, 255),
    ParamSpec('segmentation.dark_close_px', 7, 'Closing of the dark-piece mask (dark and '
              'texture cues), px.', 1, 101),
    ParamSpec('segmentation.diff_threshold', 25.0, 'Colour distance to the belt that counts '
              'as object (max over B, G, R); 25 keeps the shaded rims of the sim\'s pieces '
              '(40 lost a small dark piece and 10 % of IoU).', 1.0, 255.0),
    ParamSpec('segmentation.dark_threshold', 0.0, 'Grey levels darker than the belt that '
              'count as object (0 = off).', 0.0, 255.0),
    ParamSpec('segmentation.blur_px', 5, 'Box blur before differencing, px (odd).', 1, 101),
    ParamSpec('segmentation.open_px', 5, 'Opening against speckle, px.', 1, 101),
    ParamSpec('segmentation.close_px', 7, 'Closing of gaps inside objects, px.', 1, 101),
    ParamSpec('segmentation.min_area_px', 150, 'Smallest region kept, px.', 1, 10**8),
    ParamSpec('segmentation.max_area_fraction', 0.5, 'Largest region kept, share of the '
              'image.', 1e-6, 1.0),
    ParamSpec('segmentation.split_touching', True, 'Separate touching objects (distance '
              'transform seeds + marker partition).'),
    ParamSpec('segmentation.split_ratio', 1.3, "A piece's half-width (a distance-transform "
              "maximum) over the neck's that joins it to another, from which the two are split.",
              1.01, 100.0),
    ParamSpec('segmentation.min_peak_px', 6.0, 'Smallest object half-width that seeds its own '
              'object, px.', 0.0, 1e4),
    ParamSpec('segmentation.border_margin_px', 2, 'Frame width in which a mask counts as not '
              'fully in view, px.', 0, 1000),
    ParamSpec('tracking.speed_mps', 0.35, 'Belt speed along +x, m/s.', -10.0, 10.0),
    ParamSpec('tracking.gate_m', 0.04, 'Largest prediction-to-observation distance of a '
              'match, m.', 1e-4, 10.0),
    ParamSpec('tracking.max_missed_frames', 3, 'Frames a track survives unseen.', 0, 10_000),
    ParamSpec('tracking.exit_x_m', 10.0, 'Tracks predicted beyond this x are dropped, m.',
              -1e4, 1e4),
    ParamSpec('classifier.model_path', DEFAULT_MODEL, "Material classifier .joblib; 'default' "
              "or 'sim' = the shipped sim model, 'cdw' = the shipped real-CDW model, 'none' = no "
              "classification."),
    ParamSpec('classifier.min_confidence', 0.6, "Below this top probability the material is "
              "'unknown': a piece the robot leaves rather than mis-sorts.", 0.0, 1.0),
    ParamSpec('classifier.label_map', list(DEFAULT_LABEL_ENTRIES), "Classifier label -> the "
              "cell's sorting class, as 'label=material' (stone, wood or plastic); labels not "
              "listed are 'unknown'."),
    ParamSpec('diagnostics_period_s', 1.0, 'Period of /diagnostics, s of wall time (so it '
              'reports even while /clock is missing).', 0.05, 3600.0),
)

GRASP_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec('gripper', 'finger', 'End effector the grasps are made for (a gripper of '
              'config/robots/grippers.yaml, which holds its geometry).',
              choices=tuple(g.value for g in GripperKind)),
    ParamSpec('min_size_m', 0.025, 'Objects whose longer side is shorter are refused, m.',
              0.0, 1.0),
    ParamSpec('vacuum_height_m', 0.02, 'TCP height of a vacuum grasp above the belt top when '
              "the piece's height is unknown, m.", -0.1, 1.0),
    ParamSpec('vacuum_press_m', 0.004, "With the piece's height known, the vacuum TCP goes "
              'this far below its top, m.', 0.0, 0.05),
    ParamSpec('cell.material_bins.stone', 'bin_stone', 'Bin of stone (config/cell.yaml).'),
    ParamSpec('cell.material_bins.wood', 'bin_wood', 'Bin of wood (config/cell.yaml).'),
    ParamSpec('cell.material_bins.plastic', 'bin_plastic', 'Bin of plastic (config/cell.yaml).'),
    ParamSpec('default_bin', 'bin_reject', "Bin of materials without an entry ('unknown')."),
    ParamSpec('diagnostics_period_s', 1.0, 'Period of /diagnostics, s of wall time.',
              0.05, 3600.0),
)
