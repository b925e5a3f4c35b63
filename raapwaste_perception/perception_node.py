"""``raapwaste-perception``: camera images in, tracked ``DetectedObjectArray`` out.

A thin adapter on :class:`raapwaste_perception.pipeline.PerceptionPipeline`: parameters ->
settings, ``Image`` -> BGR array, one ``process`` call per frame, detections -> messages.
"""

from __future__ import annotations

import sys
import time
from collections import Counter, deque
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image

from raapwaste_msgs.msg import DetectedObjectArray
from raapwaste_perception.classification import load_classifier
from raapwaste_perception.config import PERCEPTION_PARAMS, perception_settings
from raapwaste_perception.conversions import (
    depth_to_metres,
    detections_to_msg,
    diagnostics_msg,
    image_to_bgr,
    intrinsics_from_camera_info,
)
from raapwaste_perception.errors import ImageError, ImageIssue, PerceptionError
from raapwaste_perception.frame_sequence import FrameSequence
from raapwaste_perception.pipeline import PerceptionPipeline
from raapwaste_perception.projection import BeltProjector, CameraIntrinsics, belt_roi
from raapwaste_perception.segmentation import BeltSegmenter
from raapwaste_perception.tracking import BeltTracker
from raapwaste_runtime.node_main import ConfigurationError, run_node
from raapwaste_runtime.pace_report import PaceReporter
from raapwaste_runtime.parameters import declare_parameters
from raapwaste_runtime.stamps import time_to_s

IMAGE_TOPIC = '/camera/image_raw'
DEPTH_TOPIC = '/camera/depth/image_raw'
_DEPTH_FRAMES_KEPT = 4
"""Depth images kept to meet their colour frame (they may arrive first or a frame apart)."""
_SAME_STAMP_S = 1e-4
"""A colour and a depth frame of one capture carry one stamp: this close, they are one."""
CAMERA_INFO_TOPIC = '/camera/camera_info'
DETECTIONS_TOPIC = '/raapwaste/detections'


class PerceptionNode(Node):
    """Segments, localises, tracks and classifies the objects on the belt.

    Node name: ``raapwaste_perception``.

    Subscriptions:
        ``/camera/image_raw`` (sensor_msgs/Image; rgb8, bgr8, rgba8 or bgra8, any row padding;
        best effort, or reliable with ``camera.reliable``; ``camera.queue_depth`` frames):
        one pipeline update per frame, at the frame's header stamp.
        ``/camera/camera_info`` (sensor_msgs/CameraInfo): intrinsics (K and size) when
        ``camera.use_camera_info``; until one arrives the parameters are used.
        ``/camera/depth/image_raw`` (sensor_msgs/Image, REP 118: 32FC1 m or 16UC1 mm,
        registered to the colour image and stamped like it) with ``camera.depth``: each
        piece's height, which the grasp generator needs for a vacuum cup; a colour frame
        without its depth image gives heights of 0 (unknown), counted as ``depth_missing``.
    Publishers:
        ``/raapwaste/detections`` (raapwaste_msgs/DetectedObjectArray, frame ``conveyor``,
        stamped with the image's stamp): every processed frame, with the objects first
        reported in it (each physical object once, when fully in view; may be empty).
        ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), every ``diagnostics_period_s`` of
        wall time: frames received/processed/lost, bad frames by reason, dropped regions by
        reason, tracker issues, objects reported, last latency; WARN after a bad or lost frame.
    Parameters: :data:`raapwaste_perception.config.PERCEPTION_PARAMS` (name, default, unit,
        range; ``config/perception.yaml``): camera intrinsics and pose in the conveyor frame,
        projection plane, belt width, segmentation thresholds, belt speed and tracking gate,
        classifier model path ('default' = shipped model, 'none') and minimum confidence.
        ``use_sim_time`` as every node: stamps come from the images, so sim time just works.

    A bad frame (empty, unsupported encoding, truncated, wrong size) is logged with its
    reason, counted and skipped; the node never stops on input. A frame that never arrived (a
    gap in the camera publisher's sequence numbers: the queue overflowed while the node was
    busy or stalled, or best effort dropped it) is counted as ``frames_lost`` and logged.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('raapwaste_perception', **kwargs)
        values = declare_parameters(self, PERCEPTION_PARAMS)
        self._pace = PaceReporter(self)  # the sim waits for it (lock-step pacing)
        try:
            self.settings = perception_settings(values)
            classifier = load_classifier(values['classifier.model_path'],
                                         values['classifier.min_confidence'])
        except PerceptionError as err:
            raise ConfigurationError(str(err)) from err
        self._use_camera_info = bool(values['camera.use_camera_info'])
        self._model_name = 'none' if classifier is None else str(values['classifier.model_path'])
        self._tracker: BeltTracker[Any] = BeltTracker(self.settings.tracker)
        self._classifier = classifier
        self._counts: Counter[str] = Counter()
        self._bad_since_report = 0
        self._lost_since_report = 0
        self._sequence = FrameSequence()
        self._last_latency_ms = float('nan')
        self._intrinsics_source = 'parameters'
        self.pipeline = self._make_pipeline(self.settings.intrinsics)
        self._publisher = self.create_publisher(DetectedObjectArray, DETECTIONS_TOPIC, 10)
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._queue_depth = int(values['camera.queue_depth'])
        image_qos = QoSProfile(
            history=QoSHistoryPolicy.KEEP_LAST, depth=self._queue_depth,
            reliability=QoSReliabilityPolicy.RELIABLE if values['camera.reliable']
            else QoSReliabilityPolicy.BEST_EFFORT, durability=QoSDurabilityPolicy.VOLATILE)
        self._depth: deque[tuple[float, Any]] = deque(maxlen=_DEPTH_FRAMES_KEPT)
        self._use_depth = bool(values['camera.depth'])
        if self._use_depth:
            # made first: of a depth and a colour frame waiting together, the depth is taken
            # first, so the colour frame finds it
            self.create_subscription(Image, DEPTH_TOPIC, self._on_depth, image_qos)
        self.create_subscription(Image, IMAGE_TOPIC, self._on_image, image_qos)
        self.create_subscription(CameraInfo, CAMERA_INFO_TOPIC, self._on_camera_info, 10)
        # wall time, so diagnostics flow even before the sim publishes /clock
        self.create_timer(float(values['diagnostics_period_s']), self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'perception ready: classifier {self._model_name}, camera at '
            f'{self.settings.conveyor_T_camera[:3, 3].round(3).tolist()}')

    def _make_pipeline(self, intrinsics: CameraIntrinsics) -> PerceptionPipeline:
        """Camera-dependent parts rebuilt; the tracker (and its ids) is kept."""
        st = self.settings
        projector = BeltProjector(intrinsics, st.conveyor_T_camera)
        roi = belt_roi(projector, st.belt_half_width_m, st.plane_z_m)
        return PerceptionPipeline(BeltSegmenter(st.segmenter, roi=roi), self._classifier,
                                  projector, self._tracker, plane_z_m=st.plane_z_m,
                                  label_map=st.label_map)

    def _on_camera_info(self, msg: CameraInfo) -> None:
        if not self._use_camera_info:
            return
        try:
            intrinsics = intrinsics_from_camera_info(msg)
        except PerceptionError as err:
            self._counts['bad_camera_info'] += 1
            self.get_logger().warning(f'camera_info ignored: {err}', throttle_duration_sec=5.0)
            return
        if intrinsics != self.pipeline.projector.intrinsics:
            self.pipeline = self._make_pipeline(intrinsics)
            self._intrinsics_source = 'camera_info'
            self.get_logger().info(f'intrinsics from camera_info: {intrinsics}')

    def _reject(self, issue: ImageIssue, reason: str) -> None:
        self._counts[f'bad_image.{issue.value}'] += 1
        self._bad_since_report += 1
        self.get_logger().warning(f'image skipped ({issue.value}): {reason}',
                                  throttle_duration_sec=2.0)

    def _count_lost(self, info: dict[str, Any], stamp_s: float) -> None:
        lost = self._sequence.update(info.get('publication_sequence_number'))
        # With two camera publishers their numbers interleave: a gap means nothing. Asked only
        # when there is a gap (a graph query, not for every frame).
        if lost and self.count_publishers(IMAGE_TOPIC) != 1:
            lost = 0
        if lost:
            self._counts['frames_lost'] += lost
            self._lost_since_report += lost
            self.get_logger().warning(
                f'{lost} camera frames lost before the frame at {stamp_s:.3f} s '
                f'({self._counts["frames_lost"]} in all): published but never received; the '
                f'queue of {self._queue_depth} overflowed while this node was busy or stalled, or '
                'best effort dropped them (camera.reliable with a reliable publisher resends)',
                throttle_duration_sec=2.0)

    def _on_depth(self, msg: Image) -> None:
        try:
            depth = depth_to_metres(msg)
        except ImageError as err:
            self._counts[f'bad_depth.{err.issue.value}'] += 1
            self.get_logger().warning(f'depth image skipped ({err.issue.value}): {err}',
                                      throttle_duration_sec=2.0)
            return
        self._depth.append((time_to_s(msg.header.stamp), depth))

    def _depth_at(self, stamp_s: float) -> Any:
        """The depth image of the colour frame at ``stamp_s``, or None."""
        if not self._use_depth:
            return None
        for t_s, depth in self._depth:
            if abs(t_s - stamp_s) < _SAME_STAMP_S:
                return depth
        self._counts['depth_missing'] += 1
        return None

    def _on_image(self, msg: Image, info: dict[str, Any]) -> None:
        self._counts['frames_received'] += 1
        self._count_lost(info, time_to_s(msg.header.stamp))
        try:
            image = image_to_bgr(msg)
        except ImageError as err:
            self._reject(err.issue, str(err))
            return
        k = self.pipeline.projector.intrinsics
        if image.shape[:2] != (k.height_px, k.width_px):
            self._reject(ImageIssue.WRONG_SIZE, f'{image.shape[1]}x{image.shape[0]}, the camera '
                         f'is calibrated for {k.width_px}x{k.height_px}')
            return
        stamp_s = time_to_s(msg.header.stamp)
        t0 = time.perf_counter()
        result = self.pipeline.process(image, stamp_s, self._depth_at(stamp_s))
        self._last_latency_ms = 1e3 * (time.perf_counter() - t0)
        self._counts['frames_processed'] += 1
        self._counts['objects_reported'] += len(result.detections)
        for reason, n in result.dropped.items():
            self._counts[f'dropped.{reason.value}'] += n
        for issue, n in result.issues.items():
            self._counts[f'tracker.{issue.value}'] += n
            self.get_logger().warning(f'frame at {stamp_s:.3f} s: {issue.value} ({n})',
                                      throttle_duration_sec=2.0)
        self._publisher.publish(detections_to_msg(result.detections, stamp_s))

    def _publish_diagnostics(self) -> None:
        values: dict[str, object] = dict(sorted(self._counts.items()))
        values.update(classifier=self._model_name, intrinsics=self._intrinsics_source,
                      last_latency_ms=f'{self._last_latency_ms:.2f}',
                      active_tracks=len(self._tracker.active_ids))
        bad, lost = self._bad_since_report, self._lost_since_report
        self._bad_since_report = self._lost_since_report = 0
        message = (f'{bad} bad and {lost} lost frames in the last period' if bad or lost
                   else 'ok')
        self._diagnostics.publish(diagnostics_msg(
            'raapwaste_perception: pipeline', self.get_clock().now().to_msg(), message, values,
            warn=bad > 0 or lost > 0, hardware_id='camera'))


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``raapwaste-perception``."""
    return run_node(PerceptionNode, args)


if __name__ == '__main__':
    sys.exit(main())
