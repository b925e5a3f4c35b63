"""raapwaste-viewer: the graph's live view in Foxglove (``viewer.CellView``)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from std_msgs.msg import String

from raapwaste_launch.viewer import TOPICS, VIEW_PORT, CellView, GraspView, PieceView
from raapwaste_msgs.msg import (
    DetectedObjectArray,
    GraspCandidateArray,
    ManipulationPlan,
    SimEvent,
    SortingMetrics,
)
from raapwaste_robots import load_cell
from raapwaste_robots.loader import load_robot
from raapwaste_robots.model import RobotConfigError
from raapwaste_robots.selection import SELECTION_PARAMS
from raapwaste_runtime.diagnostic_names import PLAN_TOPIC
from raapwaste_runtime.node_main import ConfigurationError, run_node
from raapwaste_runtime.parameters import ParamSpec, declare_parameters
from raapwaste_runtime.stamps import time_to_s
from raapwaste_scheduler.conversions import grasp_from_msg

VIEWER_PARAMS: tuple[ParamSpec, ...] = (
    ParamSpec('robot', 'ur5e', 'Robot model (config/robots/<robot>.yaml): its links and TCP.',
              read_only=True),
    ParamSpec('gripper', 'vacuum', 'Gripper kind.', choices=('vacuum', 'finger'),
              read_only=True),
    *SELECTION_PARAMS,
    ParamSpec('port', VIEW_PORT, 'Port of the Foxglove WebSocket server (0: any free port).', 0,
              65535, read_only=True),
    ParamSpec('host', '127.0.0.1', 'Address the server listens on (localhost: this machine '
              'only).', read_only=True),
    ParamSpec('rate_hz', 10.0, 'Sim-time rate of the robot, pieces and grasps updates, Hz.',
              0.5, 60.0, read_only=True),
    ParamSpec('projection_count', 24, "Projections drawn per grasp (the scheduler's k).", 0,
              200, read_only=True),
    ParamSpec('projection_step_s', 0.2, "Sim seconds between projections (the scheduler's).",
              0.01, 5.0, read_only=True),
)
_GONE = (SimEvent.PLACED, SimEvent.DROPPED, SimEvent.LEFT_BELT)


class ViewerNode(Node):
    """Node ``raapwaste_viewer`` (runs on sim time): serves the cell to Foxglove.

    Subscriptions: ``/joint_states`` (JointState), ``/raapwaste/detections``
    (DetectedObjectArray: the pieces, moved on with the belt), ``/raapwaste/sim/events``
    (SimEvent: held, gone), ``/raapwaste/grasps`` (GraspCandidateArray),
    ``/raapwaste/executor/plan`` (ManipulationPlan), ``/camera/image_raw`` (Image),
    ``/raapwaste/metrics`` (SortingMetrics), ``/raapwaste/bt/snapshot`` (String).
    Serves: a Foxglove WebSocket on ``host:port`` (the channels of
    :mod:`raapwaste_launch.viewer`). Parameters: ``VIEWER_PARAMS``.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('raapwaste_viewer', **kwargs)
        self.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, True)])
        v = declare_parameters(self, VIEWER_PARAMS)
        try:
            self._robot = load_robot(str(v['robot']), str(v['gripper']), cell=str(v['cell']),
                                     motion_profile=str(v['motion_profile']))
            cell = load_cell(name=str(v['cell']))
        except RobotConfigError as exc:
            raise ConfigurationError(f'robot: {exc}') from exc
        self._speed = cell.belt_speed_mps
        try:
            self._view = CellView(self._robot, cell, int(v['port']), str(v['host']),
                                  (int(v['projection_count']), float(v['projection_step_s'])))
        except RuntimeError as exc:  # the port is taken
            raise ConfigurationError(f'port {v["port"]}: {exc}') from exc
        self._q: tuple[float, ...] | None = None
        self._joint_names = tuple(self._robot.joint_names)
        self._pieces: dict[int, tuple[PieceView, float]] = {}  # id -> (at detection, stamp)
        self._held = -1
        self._grasps: dict[int, GraspView] = {}
        self._view.show_cell(0.0)
        sensor = qos_profile_sensor_data
        self.create_subscription(JointState, '/joint_states', self._on_joints, 10)
        self.create_subscription(DetectedObjectArray, '/raapwaste/detections',
                                 self._on_detections, 10)
        self.create_subscription(SimEvent, '/raapwaste/sim/events', self._on_event,
                                 QoSProfile(depth=1000))
        self.create_subscription(GraspCandidateArray, '/raapwaste/grasps', self._on_grasps, 10)
        self.create_subscription(ManipulationPlan, PLAN_TOPIC, self._on_plan, 10)
        self.create_subscription(Image, '/camera/image_raw', self._on_image, sensor)
        self.create_subscription(SortingMetrics, '/raapwaste/metrics', self._on_metrics, 10)
        self.create_subscription(String, '/raapwaste/bt/snapshot', self._on_tree, 10)
        self.create_timer(1.0 / float(v['rate_hz']), self._on_timer)
        self.get_logger().info(f'Foxglove live view on ws://{v["host"]}:{self._view.port} '
                               '(layout: config/foxglove/raapwaste.json)')

    @property
    def port(self) -> int:
        return self._view.port

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def destroy_node(self) -> None:
        self._view.close()
        super().destroy_node()

    def _on_joints(self, msg: JointState) -> None:
        by_name = dict(zip(msg.name, msg.position, strict=False))
        if all(n in by_name for n in self._joint_names):
            self._q = tuple(float(by_name[n]) for n in self._joint_names)

    def _on_detections(self, msg: DetectedObjectArray) -> None:
        for obj in msg.objects:
            outline = tuple((float(p.x), float(p.y)) for p in obj.contour.points)
            if len(outline) < 3:
                continue  # bad input: nothing to draw
            self._pieces[int(obj.id)] = (PieceView(int(obj.id), str(obj.material), outline,
                                                   max(float(obj.height_m), 0.01)),
                                         time_to_s(obj.header.stamp))

    def _on_event(self, msg: SimEvent) -> None:
        oid = int(msg.object_id)
        if msg.event == SimEvent.GRASPED:
            self._held = oid
        elif msg.event == SimEvent.RELEASED and self._held == oid:
            self._held = -1
        elif msg.event in _GONE:
            self._pieces.pop(oid, None)
            self._grasps.pop(oid, None)
            if self._held == oid:
                self._held = -1

    def _on_grasps(self, msg: GraspCandidateArray) -> None:
        for c in msg.candidates:
            grasp = grasp_from_msg(c)
            if isinstance(grasp, str):  # the scheduler refuses it too: nothing to draw
                self.get_logger().debug(f'grasp not drawn: {grasp}')
                continue
            self._grasps[grasp.object_id] = GraspView.of(grasp)

    def _on_plan(self, msg: ManipulationPlan) -> None:
        path = [tuple(p.positions) for s in msg.segments for p in s.trajectory.points]
        if path and all(len(q) == len(self._joint_names) for q in path):
            self._view.show_plan(self._now_s(), path)
        self._grasps.pop(int(msg.object_id), None)  # planned: no longer a candidate

    def _on_image(self, msg: Image) -> None:
        if not self._view.watched(TOPICS[5]):
            return  # a frame is 0.9 MB: copied only for a client that watches it
        self._view.show_image(time_to_s(msg.header.stamp), int(msg.width), int(msg.height),
                              str(msg.encoding), int(msg.step), bytes(msg.data))

    def _on_metrics(self, msg: SortingMetrics) -> None:
        c = msg.total
        self._view.show_metrics(time_to_s(msg.header.stamp), {
            'st_per_min': msg.sorting_throughput_per_min, 'sr_pct': msg.sorting_ratio_pct,
            'gs_pct': msg.grasping_success_pct, 'pr_per_min': msg.placement_rate_per_min,
            'spawned': int(c.spawned), 'placed_correct': int(c.placed_correct)})

    def _on_tree(self, msg: String) -> None:
        self._view.show_tree(self._now_s(), str(msg.data))

    def _on_timer(self) -> None:
        t = self._now_s()
        if self._q is not None:
            self._view.show_robot(t, self._q)
        pieces = []
        for piece, stamp in self._pieces.values():
            shift = self._speed * (t - stamp) if piece.object_id != self._held else 0.0
            pieces.append(PieceView(piece.object_id, piece.material,
                                    tuple((x + shift, y) for x, y in piece.outline_m),
                                    piece.top_z_m, held=piece.object_id == self._held))
        tcp = None
        if self._q is not None and self._held >= 0:
            tcp = [float(v) for v in self._robot.fk(self._q)[:3, 3]]  # type: ignore[arg-type]
        self._view.show_pieces(t, pieces, tcp)
        self._view.show_grasps(t, self._grasps.values(), self._speed)


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``raapwaste-viewer``."""
    return run_node(ViewerNode, args)


if __name__ == '__main__':
    sys.exit(main())
