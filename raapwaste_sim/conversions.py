"""Messages to and from raapwaste_sim's plain types; the only module besides node.py that
imports ROS message packages.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, Point32, Polygon, Pose, Vector3
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectoryPoint

from raapwaste_msgs.action import FollowJointTrajectory
from raapwaste_msgs.msg import (
    DetectedObject,
    DetectedObjectArray,
    ManipulationPlan,
    MaterialCounts,
    SortingMetrics,
)
from raapwaste_msgs.msg import GripperCommand as GripperCommandMsg
from raapwaste_msgs.msg import GripperState as GripperStateMsg
from raapwaste_msgs.msg import SimEvent as SimEventMsg
from raapwaste_robots.materials import SORTED_MATERIALS, Material
from raapwaste_robots.model import JointStateSample
from raapwaste_runtime.stamps import s_to_time, time_to_s
from raapwaste_sim.camera import CameraFrame, CameraIntrinsics
from raapwaste_sim.controller import ControllerFeedback, JointTolerance, TrajectoryGoal
from raapwaste_sim.events import EventKind, GroundTruthDetection, SimEvent
from raapwaste_sim.gripper import GripperCommand, GripperKind, GripperState
from raapwaste_sim.metrics import Counts, Fate, MetricsReport, headline
from raapwaste_sim.timeline import SegmentSpan
from raapwaste_sim.trajectory import TrajectoryPoint

CONVEYOR_FRAME = 'conveyor'
CAMERA_FRAME = 'camera_optical'

EVENT_CODES = {
    EventKind.SPAWNED: SimEventMsg.SPAWNED, EventKind.GRASPED: SimEventMsg.GRASPED,
    EventKind.PLACED: SimEventMsg.PLACED, EventKind.DROPPED: SimEventMsg.DROPPED,
    EventKind.LEFT_BELT: SimEventMsg.LEFT_BELT, EventKind.MISSED: SimEventMsg.MISSED,
    EventKind.RELEASED: SimEventMsg.RELEASED,
}
EVENT_KINDS = {code: kind for kind, code in EVENT_CODES.items()}
_MATERIAL_NAMES = {m.value for m in SORTED_MATERIALS}


def header(t_s: float, frame_id: str = CONVEYOR_FRAME) -> Header:
    return Header(stamp=s_to_time(t_s), frame_id=frame_id)


def clock_msg(t_s: float) -> Clock:
    return Clock(clock=s_to_time(t_s))


def joint_state_msg(sample: JointStateSample) -> JointState:
    return JointState(header=header(sample.stamp_s, ''), name=list(sample.names),
                      position=[float(q) for q in sample.positions],
                      velocity=[float(v) for v in sample.velocities])


def image_msg(frame: CameraFrame) -> Image:
    height, width = frame.rgb.shape[:2]
    return Image(header=header(frame.stamp_s, CAMERA_FRAME), height=height, width=width,
                 encoding='rgb8', is_bigendian=0, step=3 * width, data=frame.rgb.tobytes())


def depth_msg(frame: CameraFrame) -> Image:
    """The frame's depth as REP 118 wants it: 32FC1, metres along the optical axis, registered
    to the colour image (one render, one camera) and stamped like it."""
    height, width = frame.depth_m.shape
    depth = np.ascontiguousarray(frame.depth_m, dtype='<f4')
    return Image(header=header(frame.stamp_s, CAMERA_FRAME), height=height, width=width,
                 encoding='32FC1', is_bigendian=0, step=4 * width, data=depth.tobytes())


def camera_info_msg(intrinsics: CameraIntrinsics, t_s: float) -> CameraInfo:
    k = intrinsics
    return CameraInfo(
        header=header(t_s, CAMERA_FRAME), height=k.height_px, width=k.width_px,
        distortion_model='plumb_bob', d=[0.0] * 5, k=list(k.k),
        r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p=[k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0])


def sim_event_msg(event: SimEvent) -> SimEventMsg:
    x, y, z = event.position_m
    pose = Pose()
    pose.position = Point(x=x, y=y, z=z)
    return SimEventMsg(header=header(event.t_s), event=EVENT_CODES[event.kind],
                       object_id=max(event.object_id, 0),  # -1 (no object) -> 0
                       material=event.material.value if event.material else '',
                       bin=event.bin_name, pose=pose, robot=event.robot)


def detection_array_msg(t_s: float, detections: list[GroundTruthDetection],
                        belt_speed_mps: float) -> DetectedObjectArray:
    objects = []
    for d in detections:
        objects.append(DetectedObject(
            header=header(d.stamp_s), id=d.object_id, material=d.material.value,
            confidence=1.0,
            contour=Polygon(points=[Point32(x=float(x), y=float(y), z=0.0)
                                    for x, y in d.contour_m]),
            centroid=Point(x=d.centroid_m[0], y=d.centroid_m[1], z=0.0), height_m=d.top_z_m,
            conveyor_velocity=Vector3(x=belt_speed_mps, y=0.0, z=0.0)))
    return DetectedObjectArray(header=header(t_s), objects=objects)


def gripper_state_msg(state: GripperState, t_s: float) -> GripperStateMsg:
    return GripperStateMsg(
        header=header(t_s, ''),
        gripper_type=(GripperStateMsg.GRIPPER_VACUUM if state.kind is GripperKind.VACUUM
                      else GripperStateMsg.GRIPPER_FINGER),
        opening_m=state.opening_m if state.kind is GripperKind.FINGER else 0.0,
        pressure_pa=state.pressure_pa if state.kind is GripperKind.VACUUM else 0.0,
        object_held=state.held_object_id >= 0, held_object_id=max(state.held_object_id, 0))


def gripper_command_from_msg(msg: GripperCommandMsg, kind: GripperKind,
                             default_vacuum_pa: float) -> GripperCommand | None:
    """The common-interface command, or None for ACTION_NONE / a vacuum's PREPARE.

    Vacuum GRASP with pressure 0 uses ``default_vacuum_pa`` (the gripper model's grip
    pressure); RELEASE vents (0 Pa, or the given
    blow-off pressure). Finger: every action but NONE sets the opening to ``opening_m``; GRASP
    makes it a grasp attempt.
    """
    action = msg.action
    if action == GripperCommandMsg.ACTION_NONE:
        return None
    if kind is GripperKind.VACUUM:
        if action == GripperCommandMsg.ACTION_GRASP:
            return GripperCommand.vacuum(msg.pressure_pa or default_vacuum_pa)
        if action == GripperCommandMsg.ACTION_RELEASE:
            return GripperCommand.vacuum(max(msg.pressure_pa, 0.0))
        return None
    return GripperCommand.finger(msg.opening_m,
                                 grasp=action == GripperCommandMsg.ACTION_GRASP)


def trajectory_goal_from_msg(goal: FollowJointTrajectory.Goal) -> TrajectoryGoal:
    """The controller's goal; a zero header stamp means "start now" (start_time_s = 0)."""
    trajectory = goal.trajectory
    points = tuple(
        TrajectoryPoint(positions=tuple(p.positions),
                        time_from_start_s=time_to_s(p.time_from_start),
                        velocities=tuple(p.velocities) if len(p.velocities) else None,
                        accelerations=tuple(p.accelerations) if len(p.accelerations) else None)
        for p in trajectory.points)

    def tolerances(items: list) -> tuple[JointTolerance, ...]:
        return tuple(JointTolerance(t.name, t.position, t.velocity, t.acceleration)
                     for t in items)

    return TrajectoryGoal(
        joint_names=tuple(trajectory.joint_names), points=points,
        start_time_s=time_to_s(trajectory.header.stamp),
        path_tolerance=tolerances(goal.path_tolerance),
        goal_tolerance=tolerances(goal.goal_tolerance),
        goal_time_tolerance_s=time_to_s(goal.goal_time_tolerance))


def feedback_msg(feedback: ControllerFeedback,
                 joint_names: tuple[str, ...]) -> FollowJointTrajectory.Feedback:
    d = feedback.desired
    return FollowJointTrajectory.Feedback(
        header=header(feedback.t_s, ''), joint_names=list(joint_names),
        desired=JointTrajectoryPoint(positions=d.positions.tolist(),
                                     velocities=d.velocities.tolist(),
                                     accelerations=d.accelerations.tolist()),
        actual=JointTrajectoryPoint(positions=feedback.actual.positions.tolist(),
                                    velocities=feedback.actual.velocities.tolist()),
        error=JointTrajectoryPoint(positions=feedback.error.positions.tolist(),
                                   velocities=feedback.error.velocities.tolist()))


BUCKET_FIELDS: tuple[str, ...] = tuple(
    {Fate.PLACED_WRONG: 'placed_wrong_bin'}.get(fate, fate.value) for fate in Fate)
"""The ``MaterialCounts`` field of each terminal bucket, in :class:`Fate`'s order: every spawned
piece is in exactly one."""


def _counts_msg(name: str, c: Counts) -> MaterialCounts:
    return MaterialCounts(
        material=name, spawned=c.spawned, detected=c.detected, planned=c.plan_executed,
        approached=c.approached, grasped=c.grasped, missed=c.missed,
        **{field: getattr(c, fate.value) for fate, field in zip(Fate, BUCKET_FIELDS)})


def metrics_msg(report: MetricsReport, t_s: float) -> SortingMetrics:
    return SortingMetrics(
        header=header(t_s, ''), **headline(report),
        total=_counts_msg('all', report.totals),
        per_material=[_counts_msg(name, c) for name, c in report.by_material.items()])


def sim_event_from_msg(msg: SimEventMsg) -> SimEvent:
    """The plain event of a SimEvent message (object id 0 of a MISSED event = no object)."""
    kind = EVENT_KINDS[msg.event]
    material = Material(msg.material) if msg.material in _MATERIAL_NAMES else None
    object_id = -1 if kind is EventKind.MISSED and msg.object_id == 0 else int(msg.object_id)
    p = msg.pose.position
    # getattr: a bag recorded before lines has SimEvents without a robot (one robot's)
    return SimEvent(time_to_s(msg.header.stamp), kind, object_id, material,
                    (p.x, p.y, p.z), msg.bin, robot=int(getattr(msg, 'robot', 0)))


def segment_spans_from_plan_msg(msg: ManipulationPlan) -> list[SegmentSpan]:
    """The segments of a plan the executor began: each from its trajectory's stamp (its
    absolute start) for its last point's time from start."""
    spans = []
    for segment in msg.segments:
        start = time_to_s(segment.trajectory.header.stamp)
        points = segment.trajectory.points
        duration = time_to_s(points[-1].time_from_start) if points else 0.0
        spans.append(SegmentSpan(segment.name, start, start + duration, int(msg.object_id)))
    return spans
