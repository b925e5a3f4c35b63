"""Camera model: pixel <-> conveyor-frame round trips and the geometry of a downward camera."""

from __future__ import annotations

import math

import numpy as np
import pytest

from raapwaste_perception.errors import PerceptionConfigError
from raapwaste_perception.projection import BeltProjector, CameraIntrinsics, downward_camera_pose


def _projector(yaw: float = 0.0, z: float = 1.0) -> BeltProjector:
    return BeltProjector(CameraIntrinsics.from_fov(math.radians(60), 640, 480),
                         downward_camera_pose(0.4, -0.05, z, yaw))


def test_principal_point_looks_at_the_point_below_the_camera() -> None:
    p = _projector()
    assert p.pixels_to_belt([319.5, 239.5]) == pytest.approx([0.4, -0.05])


def test_image_u_runs_along_travel_and_v_along_minus_y() -> None:
    p = _projector()
    a, b, c = p.pixels_to_belt(np.array([[100.0, 200.0], [101.0, 200.0], [100.0, 201.0]]))
    assert b[0] > a[0] and b[1] == pytest.approx(a[1])
    assert c[1] < a[1] and c[0] == pytest.approx(a[0])


def test_ground_sampling_distance_from_fov() -> None:
    p = _projector(z=1.0)
    width_on_belt = 2 * math.tan(math.radians(30))
    assert p.metres_per_pixel() == pytest.approx(width_on_belt / 640, rel=1e-9)


@pytest.mark.parametrize('yaw', [0.0, 0.7, -2.0, math.pi])
@pytest.mark.parametrize('plane_z', [0.0, 0.05])
def test_round_trip_pixels_belt_pixels(yaw: float, plane_z: float) -> None:
    p = _projector(yaw)
    rng = np.random.default_rng(0)
    uv = rng.uniform([0, 0], [640, 480], (50, 2))
    xy = p.pixels_to_belt(uv, plane_z)
    back = p.belt_to_pixels(np.hstack([xy, np.full((50, 1), plane_z)]))
    assert back == pytest.approx(uv, abs=1e-8)


def test_round_trip_belt_pixels_belt() -> None:
    p = _projector(0.3)
    xy = np.array([[0.4, -0.05], [0.6, 0.1], [0.2, -0.2]])
    assert p.pixels_to_belt(p.belt_to_pixels(xy)) == pytest.approx(xy, abs=1e-12)


def test_explicit_intrinsics_are_used() -> None:
    k = CameraIntrinsics(fx=500.0, fy=400.0, cx=300.0, cy=200.0, width_px=640, height_px=480)
    p = BeltProjector(k, downward_camera_pose(0.0, 0.0, 1.0))
    assert p.pixels_to_belt([800.0, 200.0]) == pytest.approx([1.0, 0.0])
    assert p.pixels_to_belt([300.0, 600.0]) == pytest.approx([0.0, -1.0])


def test_camera_not_looking_down_is_rejected() -> None:
    k = CameraIntrinsics.from_fov(1.0, 64, 48)
    with pytest.raises(PerceptionConfigError, match='down'):
        BeltProjector(k, np.eye(4))


@pytest.mark.parametrize('kwargs, name', [({'hfov_rad': 0.0}, 'hfov_rad'),
                                          ({'hfov_rad': 4.0}, 'hfov_rad'),
                                          ({'hfov_rad': float('nan')}, 'hfov_rad')])
def test_bad_fov_raises_naming_the_parameter(kwargs, name) -> None:
    with pytest.raises(ValueError, match=name):
        CameraIntrinsics.from_fov(width_px=640, height_px=480, **kwargs)
