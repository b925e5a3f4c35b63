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
