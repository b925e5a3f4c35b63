"""The per-frame pipeline on synthetic moving scenes, and the YAML configs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from raapwaste_perception.config import grasp_config, perception_settings, read_ros_params
from raapwaste_perception.evaluation import synthetic_run
from raapwaste_perception.grasp import GraspGenerator, GripperKind
from raapwaste_perception.pipeline import PerceptionPipeline
from raapwaste_perception.projection import BeltProjector
from raapwaste_perception.segmentation import BeltSegmenter
from raapwaste_perception.tracking import BeltTracker
from raapwaste_robots.materials import Material

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def test_synthetic_scene_every_object_once_within_5_mm() -> None:
    s = synthetic_run(frames=45, n_objects=8, seed=3)
    assert s.objects >= 5
    assert s.duplicates == 0 and s.missed == 0
    assert s.centroid_error_mm_max < 5.0


def test_pipeline_from_yaml_runs_on_an_empty_belt_and_bad_frames() -> None:
    st = perception_settings(read_ros_params(CONFIG / 'perception.yaml', 'raapwaste_perception'))
    pipe = PerceptionPipeline(BeltSegmenter(st.segmenter), None,
                              BeltProjector(st.intrinsics, st.conveyor_T_camera),
                              BeltTracker(st.tracker))
    empty = np.full((st.intrinsics.height_px, st.intrinsics.width_px, 3), 40, np.uint8)
    assert pipe.process(empty, 0.0).detections == ()
    bad = pipe.process(np.zeros((3, 3), np.uint8), 0.1)
    assert bad.detections == () and sum(bad.dropped.values()) == 1
    assert pipe.process(empty, 0.05).issues  # stamp went backwards: counted


def test_grasp_yaml_loads() -> None:
    cfg = grasp_config(read_ros_params(CONFIG / 'grasp_generator.yaml',
                                       'raapwaste_grasp_generator'))
    assert cfg.gripper is GripperKind.VACUUM and cfg.finger is None
    finger = grasp_config({'gripper': 'finger'})
    assert finger.finger is not None and finger.finger.opening_max_m == 0.16
    assert GraspGenerator(cfg).target_bin(Material.WOOD) == 'bin_wood'


def test_a_piece_s_height_comes_from_the_depth_image() -> None:
    st = perception_settings(read_ros_params(CONFIG / 'perception.yaml', 'raapwaste_perception'))
    k = st.intrinsics
    projector = BeltProjector(k, st.conveyor_T_camera)
    image = np.full((k.height_px, k.width_px, 3), 40, np.uint8)
    u, v = (int(round(c)) for c in projector.belt_to_pixels(
        np.array([st.conveyor_T_camera[0, 3], st.conveyor_T_camera[1, 3], 0.0])))
    image[v - 30:v + 30, u - 40:u + 40] = 200
    # the camera looks straight down: depth along its axis is its height above a point
    camera_z = float(st.conveyor_T_camera[2, 3])
    depth = np.full(image.shape[:2], camera_z, np.float32)
    depth[v - 30:v + 30, u - 40:u + 40] = camera_z - 0.03
    depth[v - 30:v - 25, u - 40:u + 40] = np.nan  # a few pixels without depth
    heights = {}
    for name, frame_depth in (('depth', depth), ('none', None), ('wrong size', depth[1:])):
        pipe = PerceptionPipeline(BeltSegmenter(st.segmenter), None, projector,
                                  BeltTracker(st.tracker))
        reported = [d for t in range(3)
                    for d in pipe.process(image, 0.1 * t, frame_depth).detections]
        assert len(reported) == 1
        heights[name] = reported[0].height_m
    assert abs(heights['depth'] - 0.03) < 1e-3
    assert heights['none'] == 0.0 and heights['wrong size'] == 0.0  # unknown
