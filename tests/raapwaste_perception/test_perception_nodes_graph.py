"""raapwaste-perception and raapwaste-grasp-generator in their own processes, over DDS."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from raapwaste_perception.projection import BeltProjector, CameraIntrinsics, downward_camera_pose
from raapwaste_perception.synthetic import SyntheticObject, rectangle, render
from tests.ros_helpers import NodeProcess

pytestmark = pytest.mark.graph

TIMEOUT_S = 30.0
# the nodes' default camera: the sim's (1 m above x = -1.2, image top downstream)
INTRINSICS = CameraIntrinsics.from_fov(0.9036, 640, 480)
PROJECTOR = BeltProjector(INTRINSICS, downward_camera_pose(-1.2, 0.0, 1.0, -math.pi / 2))
OBJECTS = [
    SyntheticObject(1, 'plastic', rectangle(0.10, 0.05), -1.35, 0.10, 0.3, seed=1),
    SyntheticObject(2, 'wood', rectangle(0.12, 0.04), -1.15, -0.12, -0.8, seed=2),
    SyntheticObject(3, 'plastic', rectangle(0.08, 0.06), -0.98, 0.05, 1.2, seed=3),
]
# flat pieces on a static belt: project onto z = 0 and predict no motion between frames
PERCEPTION_ARGS = ['--ros-args', '-p', 'use_sim_time:=true', '-p', 'tracking.speed_mps:=0.0',
                   '-p', 'projection_plane_z_m:=0.0']


def spin_until(node: Any, done: Any, timeout_s: float = TIMEOUT_S) -> bool:
    import rclpy

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not done():
        rclpy.spin_once(node, timeout_sec=0.05)
    return bool(done())


@pytest.fixture
def client(rclpy_context: Any) -> Any:
    from rclpy.node import Node

    node = Node('perception_test_client', context=rclpy_context)
    yield node
    node.destroy_node()


def start(module: str, args: list[str], tmp_path: Path, name: str) -> NodeProcess:
    return NodeProcess([sys.executable, '-m', module, *args], name, tmp_path)


@pytest.fixture
def perception(ros_domain: int, tmp_path: Path) -> Any:
    proc = start('raapwaste_perception.perception_node', PERCEPTION_ARGS, tmp_path,
                 'perception')
    yield proc
    proc.stop()


def camera_info_msg() -> Any:
    from sensor_msgs.msg import CameraInfo

    k = INTRINSICS
    return CameraInfo(width=640, height=480, distortion_model='plumb_bob', d=[0.0] * 5,
                      k=[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0])


class CameraFeed:
    """Publishes CameraInfo + Image and collects detections and diagnostics."""

    def __init__(self, node: Any) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import CameraInfo, Image

        from raapwaste_msgs.msg import DetectedObjectArray

        self.node = node
        self.image_pub = node.create_publisher(Image, '/camera/image_raw',
                                               qos_profile_sensor_data)
        self.info_pub = node.create_publisher(CameraInfo, '/camera/camera_info', 10)
        self.arrays: list[Any] = []
        self.diagnostics: list[Any] = []
        node.create_subscription(DetectedObjectArray, '/raapwaste/detections',
                                 self.arrays.append, 10)
        node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        self.t_s = 100.0

    def connected(self) -> bool:
        return (self.image_pub.get_subscription_count() > 0
                and self.info_pub.get_subscription_count() > 0
                and self.node.count_publishers('/raapwaste/detections') > 0)

    def send(self, msg: Any) -> None:
        self.info_pub.publish(camera_info_msg())
        self.image_pub.publish(msg)

    def good_image(self) -> Any:
        from raapwaste_perception.conversions import bgr_to_image

        self.t_s += 0.2
        frame = render(OBJECTS, PROJECTOR, 0.0, 0.0, np.random.default_rng(0))
        return bgr_to_image(frame.image, self.t_s, frame_id='camera')

    def objects(self) -> list[Any]:
        return [o for a in self.arrays for o in a.objects]

    def send_good_until(self, done: Any, timeout_s: float = TIMEOUT_S) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.send(self.good_image())
            if spin_until(self.node, done, 0.3):
                return True
        return False

    def send_until_detected(self) -> bool:
        return self.send_good_until(lambda: bool(self.objects()))


def test_image_in_detections_out_with_the_right_count_and_centroids(
        perception: NodeProcess, client: Any) -> None:
    feed = CameraFeed(client)
    assert spin_until(client, feed.connected), perception.output()
    assert feed.send_until_detected(), perception.output()
    for _ in range(3):  # the same scene again: tracked, so not reported a second time
        feed.send(feed.good_image())
        spin_until(client, lambda: False, 0.3)
    objs = feed.objects()
    assert len(objs) == len(OBJECTS), perception.output()
    assert len({o.id for o in objs}) == len(OBJECTS)
    assert all(o.header.frame_id == 'conveyor' for o in objs)
    truth = {o.object_id: o.polygon_at(0.0, 0.0).mean(axis=0) for o in OBJECTS}  # rectangles
    for o in objs:
        errors = {k: math.hypot(o.centroid.x - c[0], o.centroid.y - c[1]) for k, c in
                  truth.items()}
        best = min(errors, key=errors.get)
        assert errors[best] < 0.005, (best, errors[best])  # under the 5 mm target
        assert len(o.contour.points) >= 4
        assert o.conveyor_velocity.x == 0.0
    assert feed.arrays[0].header.frame_id == 'conveyor'


def test_malformed_images_are_counted_and_the_node_goes_on(
        perception: NodeProcess, client: Any) -> None:
    from sensor_msgs.msg import Image

    feed = CameraFeed(client)
    assert spin_until(client, feed.connected), perception.output()
    bad = [Image(height=480, width=640, encoding='mono16', step=1280, data=bytes(10)),
           Image(height=480, width=640, encoding='rgb8', step=1920, data=bytes(100)),
           Image(height=10, width=10, encoding='rgb8', step=30, data=bytes(300)),
           Image()]
    assert feed.send_until_detected(), perception.output()  # the image path is up

    def counted() -> bool:
        for arr in feed.diagnostics:
            for st in arr.status:
                if st.name.startswith('raapwaste_perception'):
                    v = {kv.key: kv.value for kv in st.values}
                    if all(int(v.get(f'bad_image.{k}', 0)) >= 1 for k in (
                            'unsupported_encoding', 'truncated', 'wrong_size', 'empty')):
                        return True
        return False

    def send_bad_until_counted() -> bool:
        for _ in range(int(TIMEOUT_S)):  # best-effort QoS: a frame may be lost, send again
            for msg in bad:
                feed.send(msg)
            if spin_until(client, counted, 1.0):
                return True
        return False

    assert send_bad_until_counted(), perception.output()
    assert perception.alive()
    assert len(feed.objects()) == len(OBJECTS)
    feed.arrays.clear()
    assert feed.send_good_until(lambda: bool(feed.arrays)), perception.output()  # still working
    assert 'image skipped' in perception.output()


@pytest.fixture
def one_frame_perception(ros_domain: int, tmp_path: Path) -> Any:
    """Perception holding a single frame: a burst overflows its queue."""
    proc = start('raapwaste_perception.perception_node',
                 [*PERCEPTION_ARGS, '-p', 'camera.reliable:=true', '-p', 'camera.queue_depth:=1'],
                 tmp_path, 'perception')
    yield proc
    proc.stop()


def test_frames_the_queue_could_not_hold_are_counted_as_lost(
        one_frame_perception: NodeProcess, client: Any) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy
    from sensor_msgs.msg import Image

    from raapwaste_msgs.msg import DetectedObjectArray
    from raapwaste_perception.conversions import bgr_to_image

    # reliable: every frame reaches the node's queue, so each is processed or counted lost
    pub = client.create_publisher(Image, '/camera/image_raw', QoSProfile(
        depth=50, reliability=QoSReliabilityPolicy.RELIABLE))
    arrays: list[Any] = []
    diags: list[Any] = []
    client.create_subscription(DetectedObjectArray, '/raapwaste/detections', arrays.append, 100)
    client.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
    assert spin_until(client, lambda: pub.get_subscription_count() > 0 and client.count_publishers(
        '/raapwaste/detections') > 0), one_frame_perception.output()
    image = render(OBJECTS, PROJECTOR, 0.0, 0.0, np.random.default_rng(0)).image
    pub.publish(bgr_to_image(image, 100.0))  # the first frame counts no gap before it
    assert spin_until(client, lambda: bool(arrays)), one_frame_perception.output()
    burst = 20
    for i in range(1, burst + 1):
        pub.publish(bgr_to_image(image, 100.0 + 0.2 * i))

    def counts() -> dict[str, int]:
        for arr in reversed(diags):
            for st in arr.status:
                if st.name.startswith('raapwaste_perception'):
                    return {kv.key: int(kv.value) for kv in st.values if kv.value.isdigit()}
        return {}

    def all_accounted() -> bool:
        c = counts()
        return c.get('frames_received', 0) + c.get('frames_lost', 0) == 1 + burst

    assert spin_until(client, all_accounted), (counts(), one_frame_perception.output())
    # 20 frames published at once into a queue of one, while the node works on a frame for
    # milliseconds: how many are dropped depends on the machine, that some are does not
    assert counts().get('frames_lost', 0) > 0, (counts(), one_frame_perception.output())
    assert 'camera frames lost' in one_frame_perception.output()


@pytest.fixture
def grasp_node(ros_domain: int, tmp_path: Path) -> Any:
    proc = start('raapwaste_perception.grasp_node',
                 ['--ros-args', '--params-file', 'config/cells/shared.yaml', '-p',
                  'use_sim_time:=true'], tmp_path, 'grasp_generator')
    yield proc
    proc.stop()


def detected(oid: int, material: str, length: float, width: float, yaw: float,
             centre: tuple[float, float]) -> Any:
    from geometry_msgs.msg import Point32, Polygon, Vector3

    from raapwaste_msgs.msg import DetectedObject
    from raapwaste_runtime.stamps import s_to_time

    c, s = math.cos(yaw), math.sin(yaw)
    pts = rectangle(length, width) @ np.array([[c, -s], [s, c]]).T + centre
    msg = DetectedObject(id=oid, material=material, confidence=0.9,
                         contour=Polygon(points=[Point32(x=float(x), y=float(y))
                                                 for x, y in pts]),
                         conveyor_velocity=Vector3(x=0.35))
    msg.header.stamp = s_to_time(50.0)
    msg.header.frame_id = 'conveyor'
    return msg


def test_detections_in_grasps_out_and_refusals_counted(grasp_node: NodeProcess,
                                                       client: Any) -> None:
    from diagnostic_msgs.msg import DiagnosticArray

    from raapwaste_msgs.msg import DetectedObjectArray, GraspCandidate, GraspCandidateArray

    pub = client.create_publisher(DetectedObjectArray, '/raapwaste/detections', 10)
    grasps: list[Any] = []
    diags: list[Any] = []
    client.create_subscription(GraspCandidateArray, '/raapwaste/grasps', grasps.append, 10)
    client.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
    assert spin_until(client, lambda: pub.get_subscription_count() > 0
                      and client.count_publishers('/raapwaste/grasps') > 0), grasp_node.output()
    arr = DetectedObjectArray(objects=[detected(4, 'wood', 0.12, 0.04, 0.5, (-0.6, 0.1)),
                                       detected(5, 'stone', 0.2, 0.15, 0.0, (-0.3, 0.0))])
    arr.header.frame_id = 'conveyor'
    pub.publish(arr)
    assert spin_until(client, lambda: bool(grasps)), grasp_node.output()
    # the 0.15 m wide stone and the 0.02 m pre-shape margin exceed the 0.16 m stroke
    assert len(grasps[0].candidates) == 1
    g = grasps[0].candidates[0]
    assert g.object_id == 4 and g.target_bin == 'bin_wood'  # the cell's map
    assert g.gripper_type == GraspCandidate.GRIPPER_FINGER
    assert g.opening_width_m == pytest.approx(0.04 + 0.02, abs=1e-6)  # width + margin
    assert (g.pose.position.x, g.pose.position.y) == (pytest.approx(-0.6, abs=1e-6),
                                                      pytest.approx(0.1, abs=1e-6))
    assert g.conveyor_velocity.x == pytest.approx(0.35) and g.header.stamp.sec == 50

    def refusal_counted() -> bool:
        return any(kv.key == 'refused.too_wide' and kv.value == '1'
                   for a in diags for st in a.status for kv in st.values)

    assert spin_until(client, refusal_counted), grasp_node.output()
