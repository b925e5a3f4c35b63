"""Messages <-> library types, and the YAML files against the declared parameters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import CameraInfo, Image

from raapwaste_msgs.msg import GraspCandidate as GraspCandidateMsg
from raapwaste_perception.config import (
    GRASP_PARAMS,
    PERCEPTION_PARAMS,
    grasp_config,
    perception_settings,
    read_ros_params,
)
from raapwaste_perception.conversions import (
    bgr_to_image,
    depth_to_metres,
    detection_from_msg,
    detection_to_msg,
    grasp_to_msg,
    image_to_bgr,
    intrinsics_from_camera_info,
)
from raapwaste_perception.errors import ImageError, ImageIssue, PerceptionConfigError
from raapwaste_perception.grasp import GraspConfig, GraspGenerator, GripperKind
from raapwaste_perception.pipeline import Detection
from raapwaste_robots.loader import load_gripper
from raapwaste_robots.materials import Material
from raapwaste_runtime.parameters import check_value
from raapwaste_runtime.stamps import s_to_time, time_to_s

CONFIG = Path(__file__).resolve().parents[2] / 'config'
RNG = np.random.default_rng(4)
BGR = RNG.integers(0, 256, (5, 7, 3), dtype=np.uint8)


@pytest.mark.parametrize('encoding', ['rgb8', 'bgr8'])
def test_image_round_trips_in_either_channel_order(encoding: str) -> None:
    msg = bgr_to_image(BGR, 12.25, encoding=encoding)
    assert msg.encoding == encoding and msg.step == 21
    np.testing.assert_array_equal(image_to_bgr(msg), BGR)
    assert time_to_s(msg.header.stamp) == 12.25


@pytest.mark.parametrize('encoding,order', [('rgba8', [2, 1, 0]), ('bgra8', [0, 1, 2])])
def test_padded_rows_and_alpha_are_dropped(encoding: str, order: list[int]) -> None:
    h, w = BGR.shape[:2]
    px = np.concatenate([BGR[:, :, order], np.full((h, w, 1), 255, np.uint8)], axis=2)
    step = w * 4 + 3  # row padding, as some drivers send
    rows = np.zeros((h, step), np.uint8)
    rows[:, :w * 4] = px.reshape(h, -1)
    msg = Image(height=h, width=w, encoding=encoding, step=step, data=rows.tobytes())
    np.testing.assert_array_equal(image_to_bgr(msg), BGR)


@pytest.mark.parametrize('msg,issue', [
    (Image(), ImageIssue.EMPTY),
    (Image(height=2, width=2, encoding='mono16', step=4, data=bytes(8)),
     ImageIssue.UNSUPPORTED_ENCODING),
    (Image(height=2, width=2, encoding='rgb8', step=6, data=bytes(11)), ImageIssue.TRUNCATED),
    (Image(height=2, width=2, encoding='rgb8', step=5, data=bytes(12)), ImageIssue.TRUNCATED),
])
def test_bad_images_raise_with_a_reason(msg: Image, issue: ImageIssue) -> None:
    with pytest.raises(ImageError) as err:
        image_to_bgr(msg)
    assert err.value.issue is issue and str(err.value)


def test_camera_info_gives_intrinsics_and_refuses_an_uncalibrated_k() -> None:
    info = CameraInfo(width=640, height=480, k=[659.4, 0.0, 319.5, 0.0, 659.4, 239.5, 0, 0, 1])
    k = intrinsics_from_camera_info(info)
    assert (k.fx, k.fy, k.cx, k.cy, k.width_px, k.height_px) == (
        659.4, 659.4, 319.5, 239.5, 640, 480)
    with pytest.raises(PerceptionConfigError):
        intrinsics_from_camera_info(CameraInfo(width=640, height=480))


def test_stamps_round_trip_to_the_nanosecond() -> None:
    assert time_to_s(s_to_time(1234.000000001)) == pytest.approx(1234.000000001, abs=1e-9)
    t = s_to_time(3.9999999999)
    assert (t.sec, t.nanosec) == (4, 0)


def test_detection_survives_the_message_and_keeps_the_conveyor_frame() -> None:
    contour = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.04], [0.0, 0.04]])
    det = Detection(object_id=7, material=Material.WOOD, label='wood', confidence=0.9,
                    contour_m=contour, centroid_m=(0.05, 0.02), stamp_s=3.5,
                    velocity_mps=(0.35, 0.0), height_m=0.031)
    msg = detection_to_msg(det)
    assert msg.header.frame_id == 'conveyor' and msg.material == 'wood' and msg.id == 7
    back = detection_from_msg(msg)
    assert back.object_id == 7 and back.material is Material.WOOD and back.stamp_s == 3.5
    assert back.height_m == pytest.approx(0.031)
    np.testing.assert_allclose(back.contour_m, contour, atol=1e-7)  # Point32 is float32
    assert back.velocity_mps == (pytest.approx(0.35), 0.0)
    msg.material = 'glass'
    assert detection_from_msg(msg).material is Material.UNKNOWN


@pytest.mark.parametrize('yaw', [0.0, 0.4, -1.2, np.pi / 2])
def test_grasp_pose_points_the_tool_down_and_closes_across_the_piece(yaw: float) -> None:
    finger = load_gripper('finger')
    gen = GraspGenerator(GraspConfig(gripper=GripperKind.FINGER, finger=finger))
    c, s = np.cos(yaw), np.sin(yaw)
    rect = np.array([[-0.05, -0.02], [0.05, -0.02], [0.05, 0.02], [-0.05, 0.02]])
    contour = rect @ np.array([[c, -s], [s, c]]).T + [0.3, -0.1]
    out = gen.generate(contour, object_id=3, material=Material.STONE, stamp_s=1.0)
    assert out.candidate is not None
    msg = grasp_to_msg(out.candidate, (0.35, 0.0))
    q = msg.pose.orientation
    r = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    np.testing.assert_allclose(r[:, 2], [0, 0, -1], atol=1e-9)
    # tool x, the closing axis, across the long side
    assert abs(float(np.dot(r[:2, 0], [c, s]))) < 1e-6
    assert msg.gripper_type == GraspCandidateMsg.GRIPPER_FINGER
    assert msg.opening_width_m == pytest.approx(0.04 + finger.preshape_margin_m)
    assert msg.target_bin == 'bin_stone'
    assert (msg.pose.position.x, msg.pose.position.y) == (pytest.approx(0.3), pytest.approx(-0.1))
    assert msg.conveyor_velocity.x == 0.35


@pytest.mark.parametrize('file,node,specs', [
    ('perception.yaml', 'raapwaste_perception', PERCEPTION_PARAMS),
    ('grasp_generator.yaml', 'raapwaste_grasp_generator', GRASP_PARAMS)])
def test_yaml_values_are_declared_and_allowed(file: str, node: str, specs: tuple) -> None:
    values = read_ros_params(CONFIG / file, node)
    by_name = {s.name: s for s in specs}
    assert set(values) <= set(by_name), set(values) - set(by_name)
    for name, value in values.items():
        check_value(by_name[name], value)


def test_spec_defaults_build_valid_configs_and_the_cell_bins_are_the_defaults() -> None:
    defaults = {s.name: s.default for s in PERCEPTION_PARAMS}
    st = perception_settings(defaults)
    assert st.belt_half_width_m == 0.3 and st.conveyor_T_camera[2, 3] == 1.0
    cell = read_ros_params(CONFIG / 'cells' / 'shared.yaml', '/**')['cell']['material_bins']
    cfg = grasp_config({s.name: s.default for s in GRASP_PARAMS})
    assert dict(cfg.material_bins) == cell


def _depth_msg(values: np.ndarray, encoding: str, pad: int = 0) -> Image:
    h, w = values.shape
    rows = np.zeros((h, w * values.itemsize + pad), np.uint8)
    rows[:, :w * values.itemsize] = values.view(np.uint8).reshape(h, -1)
    return Image(height=h, width=w, encoding=encoding, is_bigendian=0,
                 step=w * values.itemsize + pad, data=rows.tobytes())


def test_depth_images_in_metres_or_millimetres_read_as_metres() -> None:
    metres = np.array([[0.5, 0.75], [np.nan, 0.0]], dtype='<f4')
    np.testing.assert_array_equal(depth_to_metres(_depth_msg(metres, '32FC1', pad=4)), metres)
    millimetres = np.array([[500, 750], [0, 1234]], dtype='<u2')
    np.testing.assert_allclose(depth_to_metres(_depth_msg(millimetres, '16UC1')),
                               [[0.5, 0.75], [0.0, 1.234]], rtol=1e-6)
    with pytest.raises(ImageError) as err:
        depth_to_metres(_depth_msg(metres, 'rgb8'))
    assert err.value.issue is ImageIssue.UNSUPPORTED_ENCODING
    short = _depth_msg(metres, '32FC1')
    short.data = short.data[:-1]
    with pytest.raises(ImageError) as err:
        depth_to_metres(short)
    assert err.value.issue is ImageIssue.TRUNCATED
