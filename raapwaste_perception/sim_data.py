"""Labelled images from the simulator's own camera (raapwaste_sim, pybullet DIRECT).

Used to train the material classifier (:mod:`raapwaste_perception.train_classifier`) and to
score the pipeline against the simulator's ground truth (:mod:`raapwaste_perception.sim_eval`):
the segmentation buffer gives each object's true mask, the physics engine its pose and the
spawn record its material. The world is a :class:`raapwaste_sim.world.SimWorld` with a
stand-in robot (one small fixed link far from the camera's view), so only the belt and the
objects are in the image. raapwaste_sim is imported here only, never by the pipeline.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from raapwaste_perception.projection import BeltProjector, CameraIntrinsics

_STAND_IN_URDF = """<?xml version="1.0"?>
<robot name="perception_stand_in">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"><inertial><mass value="0.1"/><inertia ixx="0.001" iyy="0.001"
    izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="0.05 0.05 0.05"/></geometry></visual></link>
  <joint name="z" type="prismatic"><parent link="base"/><child link="tool"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.1" effort="10" velocity="1"/></joint>
</robot>
"""
STAND_IN_BASE_XYZ_M = (2.0, 1.0, 0.5)
"""Where the stand-in robot sits: downstream and beside the belt, out of the camera's view."""


@dataclass(frozen=True)
class SimObjectTruth:
    """Ground truth of one object in one frame."""

    object_id: int
    material: str
    mask: NDArray[np.bool_]
    position_m: tuple[float, float, float]
    fully_in_view: bool
    top_z_m: float = float('nan')
    """Its highest point above the belt."""


@dataclass(frozen=True)
class SimFrame:
    """A rendered frame (BGR) and the truth of every object visible in it."""

    stamp_s: float
    image: NDArray[np.uint8]
    objects: tuple[SimObjectTruth, ...]
    depth_m: NDArray[np.float32] | None = None
    """The depth image of the same render (m along the optical axis)."""


def make_world(seed: int = 0, rate_per_min: float = 0.0) -> object:
    """A connected :class:`raapwaste_sim.world.SimWorld` (DIRECT); the caller closes it.

    Args:
        seed: Seed of the world's generator (shapes, colours, arrivals).
        rate_per_min: Poisson placement rate of the sim's own spawner (0 = scripted only).
    """
    from raapwaste_robots.model import CellDescription, GripperKind, GripperModel
    from raapwaste_sim.config import SimConfig, SpawnConfig
    from raapwaste_sim.mount import RobotMount
    from raapwaste_sim.world import SimWorld

    urdf = Path(tempfile.gettempdir()) / 'raapwaste_perception_stand_in.urdf'
    urdf.write_text(_STAND_IN_URDF)
    base = np.eye(4)
    base[:3, 3] = STAND_IN_BASE_XYZ_M
    gripper = GripperModel(name='none', kind=GripperKind.VACUUM, flange_T_tcp=np.eye(4),
                           collision=(), opening_min_m=0.0, opening_max_m=0.0, close_time_s=0.1,
                           open_time_s=0.1, cup_radius_m=0.01)
    mount = RobotMount(urdf_path=urdf, joint_names=('z',), conveyor_T_base=base,
                       home=np.zeros(1), gripper=gripper, tool_link='tool')
    cell = CellDescription(belt_length_m=10.0, belt_width_m=0.6, belt_speed_mps=0.35)
    config = SimConfig(spawn=SpawnConfig(rate_per_min=rate_per_min))
    world = SimWorld(config, mount, cell, np.random.default_rng(seed))
    world.setup()
    return world


def camera_model(world: object) -> tuple[CameraIntrinsics, NDArray[np.float64]]:
    """The sim camera's intrinsics and ``conveyor_T_camera`` as the library's types."""
    k = world.camera.intrinsics  # type: ignore[attr-defined]
    intr = CameraIntrinsics(fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy, width_px=k.width_px,
                            height_px=k.height_px)
    return intr, world.camera.conveyor_T_camera  # type: ignore[attr-defined]


def projector_of(world: object) -> BeltProjector:
    return BeltProjector(*camera_model(world))


def render_frame(world: object, margin_px: int = 3) -> SimFrame:
    """Render now; every object with pixels in view, with its true mask and pose."""
    frame = world.render()  # type: ignore[attr-defined]
    seg = frame.segmentation
    h, w = seg.shape
    truths = []
    snapshots = {o.object_id: o for o in world.object_snapshots()}  # type: ignore[attr-defined]
    for oid in (int(i) for i in np.unique(seg) if i >= 0):
        mask = seg == oid
        rows, cols = np.nonzero(mask)
        full = bool(rows.min() >= margin_px and cols.min() >= margin_px
                    and rows.max() < h - margin_px and cols.max() < w - margin_px)
        pose = world.object_pose(oid)  # type: ignore[attr-defined]
        material = world.object_spec(oid).material.value  # type: ignore[attr-defined]
        top = (float(snapshots[oid].conveyor_vertices_m()[:, 2].max()) if oid in snapshots
               else float('nan'))
        truths.append(SimObjectTruth(oid, material, mask, tuple(float(v) for v in pose[:3, 3]),
                                     full, top))
    return SimFrame(float(frame.stamp_s), np.ascontiguousarray(frame.rgb[:, :, ::-1]),
                    tuple(truths), frame.depth_m)


def scattered_scenes(n_scenes: int, seed: int, per_scene: int = 6) -> Iterator[SimFrame]:
    """``n_scenes`` frames, each with ``per_scene`` fresh pieces of random material (the sim's
    own shapes and colour jitter, random lateral position and yaw) spread along the view.

    Each batch is dropped one view length upstream and rides the belt into view, so it has
    settled when rendered and the previous batch has left the view.
    """
    from raapwaste_robots.materials import SORTED_MATERIALS

    rng = np.random.default_rng(seed)
    world = make_world(seed)
    try:
        low, high = world.camera.belt_x_range_m()  # type: ignore[attr-defined]
        travel_m = (high - low) + 0.1
        speed = world.config.belt.speed_mps  # type: ignore[attr-defined]
        steps = int(round(travel_m / speed / world.config.time_step_s))  # type: ignore
        travel_m = steps * world.config.time_step_s * speed  # type: ignore[attr-defined]
        materials = SORTED_MATERIALS
        for _ in range(n_scenes):
            xs = np.linspace(low + 0.08, high - 0.08, per_scene) + rng.uniform(
                -0.02, 0.02, per_scene)
            for x in xs:
                m = materials[int(rng.integers(len(materials)))]
                spec = world.make_object(  # type: ignore[attr-defined]
                    m, y_m=float(rng.uniform(-0.2, 0.2)),
                    yaw_rad=float(rng.uniform(-np.pi, np.pi)))
                world.spawn(spec, x_m=float(x - travel_m))  # type: ignore[attr-defined]
            world.step(steps)  # type: ignore[attr-defined]
            yield render_frame(world)
    finally:
        world.close()  # type: ignore[attr-defined]
