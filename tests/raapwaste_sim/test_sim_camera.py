"""The camera renders objects where the pinhole model says, with ground-truth segmentation."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_robots.materials import Material
from raapwaste_sim.camera import BeltCamera
from raapwaste_sim.config import CameraConfig
from raapwaste_sim.events import ground_truth_detections
from raapwaste_sim.world import SimWorld


def test_intrinsics_match_the_field_of_view() -> None:
    cam = BeltCamera(CameraConfig(width_px=640, height_px=480))
    k = cam.intrinsics
    assert k.fy == pytest.approx(240.0 / np.tan(np.radians(20.0)))  # 40 deg vertical
    assert (k.fy, k.cx, k.cy) == (k.fx, 319.5, 239.5)
    assert k.k[0] == k.fx and k.k[8] == 1.0


def test_objects_travel_up_the_image_and_pixels_map_back_to_the_belt() -> None:
    cam = BeltCamera(CameraConfig(x_m=-1.2, z_m=1.0))
    points = np.array([[-1.2, 0.0, 0.0], [-1.1, 0.0, 0.0], [-1.2, 0.1, 0.0]])
    uv = cam.project(points)
    np.testing.assert_allclose(uv[0], [319.5, 239.5])
    assert uv[1][1] < uv[0][1]  # downstream (+x) is up in the image
    assert uv[2][0] < uv[0][0]  # +y is to the left
    np.testing.assert_allclose(cam.pixels_to_belt(uv), points[:, :2], atol=1e-12)
    low, high = cam.belt_x_range_m()
    assert low < -1.2 < high


def test_render_shows_the_object_with_its_segmentation(world: SimWorld) -> None:
    oid = world.spawn(world.make_object(Material.PLASTIC, y_m=0.05), x_m=-1.25)
    world.step(24)
    frame = world.render()
    k = world.camera.intrinsics
    assert frame.rgb.shape == (k.height_px, k.width_px, 3) and frame.rgb.dtype == np.uint8
    mask = frame.segmentation == oid
    assert mask.sum() > 100
    assert set(np.unique(frame.segmentation)) == {-1, oid}
    vs, us = np.nonzero(mask)
    centre_px = world.camera.project(world.object_pose(oid)[:3, 3][None, :])[0]
    assert np.hypot(us.mean() - centre_px[0], vs.mean() - centre_px[1]) < 6.0
    # Plastic is blue; the belt is dark grey.
    obj_rgb = frame.rgb[mask].astype(float).mean(axis=0)
    belt_rgb = frame.rgb[~mask].astype(float).mean(axis=0)
    assert obj_rgb[2] > obj_rgb[0] + 30 and obj_rgb[2] > belt_rgb[2]
    top = world.object_pose(oid)[2, 3]
    assert frame.depth_m[mask].min() == pytest.approx(1.0 - top, abs=0.06)


def test_camera_rate_is_in_sim_time(world: SimWorld) -> None:
    due = 0
    for _ in range(240):
        world.step()
        due += world.camera_due()
    assert due == 6  # at 0, 0.2, 0.4, 0.6, 0.8 and 1.0 s


def test_ground_truth_detector_reports_the_projected_hull(world: SimWorld) -> None:
    oid = world.spawn(world.make_object(Material.STONE, y_m=-0.1, yaw_rad=0.7), x_m=-1.2)
    world.step(24)
    low, high = world.camera.belt_x_range_m()
    detections = ground_truth_detections(world.t_s, world.object_snapshots(), (low, high))
    assert [d.object_id for d in detections] == [oid]
    d = detections[0]
    assert d.material is Material.STONE and d.stamp_s == world.t_s
    centre = world.object_pose(oid)[:2, 3]
    assert np.hypot(*(np.array(d.centroid_m) - centre)) < 0.02
    c = d.contour_m
    area = 0.5 * np.sum(c[:, 0] * np.roll(c[:, 1], -1) - np.roll(c[:, 0], -1) * c[:, 1])
    assert area > 0.0  # counter-clockwise
    extents = world.object_spec(oid).shape.extents_m
    assert area <= extents[0] * extents[1] * 1.01
    assert ground_truth_detections(world.t_s, world.object_snapshots(), (0.0, 1.0)) == []
