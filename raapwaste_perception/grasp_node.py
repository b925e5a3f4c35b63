"""``raapwaste-grasp-generator``: ``DetectedObjectArray`` in, ``GraspCandidateArray`` out.

A thin adapter on :class:`raapwaste_perception.grasp.GraspGenerator` (vacuum: mask centre;
two fingers: the paper's Algorithm 1).
"""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from raapwaste_msgs.msg import DetectedObjectArray, GraspCandidateArray
from raapwaste_perception.config import GRASP_PARAMS, grasp_config
from raapwaste_perception.conversions import detection_from_msg, diagnostics_msg, grasps_to_msg
from raapwaste_perception.errors import PerceptionError
from raapwaste_perception.grasp import GraspGenerator
from raapwaste_runtime.node_main import ConfigurationError, run_node
from raapwaste_runtime.pace_report import PaceReporter
from raapwaste_runtime.parameters import declare_parameters

DETECTIONS_TOPIC = '/raapwaste/detections'
GRASPS_TOPIC = 'raapwaste/grasps'
"""Relative: in a line each robot's grasp generator (its gripper's) feeds its own scheduler."""


class GraspGeneratorNode(Node):
    """One grasp candidate per detected object, for the configured gripper.

    Node name: ``raapwaste_grasp_generator``.

    Subscription: ``/raapwaste/detections`` (raapwaste_msgs/DetectedObjectArray).
    Publishers:
        ``raapwaste/grasps`` (raapwaste_msgs/GraspCandidateArray, frame ``conveyor``, the
        detections' header stamp): one array per detection array (may be empty); each
        candidate keeps its detection's stamp and belt velocity, tool z down.
        ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) every ``diagnostics_period_s`` of
        wall time: detections seen, grasps published, refusals counted by reason.
    Parameters: :data:`raapwaste_perception.config.GRASP_PARAMS`
        (``config/grasp_generator.yaml``): ``gripper`` (finger | vacuum; the finger's
        geometry is its model's, ``config/robots/grippers.yaml``), ``min_size_m``,
        ``vacuum_height_m``, ``vacuum_press_m``, ``default_bin``, and the cell's material ->
        bin map ``cell.material_bins.{stone,wood,plastic}`` (pass ``config/cell.yaml``).

    Refusals (too wide, too small, bad contour or stamp) are counted by reason and logged,
    never fatal.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('raapwaste_grasp_generator', **kwargs)
        values = declare_parameters(self, GRASP_PARAMS)
        self._pace = PaceReporter(self)  # the sim waits for it (lock-step pacing)
        try:
            self.config = grasp_config(values)
        except PerceptionError as err:
            raise ConfigurationError(str(err)) from err
        self.generator = GraspGenerator(self.config)
        self._counts: Counter[str] = Counter()
        self._refused_since_report = 0
        self._publisher = self.create_publisher(GraspCandidateArray, GRASPS_TOPIC, 10)
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(DetectedObjectArray, DETECTIONS_TOPIC, self._on_detections, 10)
        self.create_timer(float(values['diagnostics_period_s']), self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'grasp generator ready: {self.config.gripper.value}, bins '
                               f'{dict(self.config.material_bins)}')

    def _on_detections(self, msg: DetectedObjectArray) -> None:
        detections = [detection_from_msg(m) for m in msg.objects]
        self._counts['detections'] += len(detections)
        grasps = []
        for det in detections:
            outcome = self.generator.generate(det.contour_m, object_id=det.object_id,
                                              material=det.material, stamp_s=det.stamp_s,
                                              height_m=det.height_m)
            if outcome.candidate is not None:
                grasps.append(outcome.candidate)
            elif outcome.refusal is not None:
                self._counts[f'refused.{outcome.refusal.value}'] += 1
                self._refused_since_report += 1
                self.get_logger().info(f'object {det.object_id} refused '
                                       f'({outcome.refusal.value}): {outcome.detail}',
                                       throttle_duration_sec=1.0)
        self._counts['grasps'] += len(grasps)
        velocities = {d.object_id: d.velocity_mps for d in detections}
        self._publisher.publish(grasps_to_msg(grasps, msg.header, velocities))

    def _publish_diagnostics(self) -> None:
        refused = self._refused_since_report
        self._refused_since_report = 0
        values: dict[str, object] = {'gripper': self.config.gripper.value,
                                     **dict(sorted(self._counts.items()))}
        self._diagnostics.publish(diagnostics_msg(
            'raapwaste_grasp_generator: grasps', self.get_clock().now().to_msg(),
            f'{refused} objects refused in the last period' if refused else 'ok', values))


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``raapwaste-grasp-generator``."""
    return run_node(GraspGeneratorNode, args)


if __name__ == '__main__':
    sys.exit(main())
