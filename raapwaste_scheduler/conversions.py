"""Messages ⇄ the scheduler's plain records. The only module here, with ``node.py``, that knows
``raapwaste_msgs``.

The plan is the one plan record (:mod:`raapwaste_robots.plans`), which has the message's
shape: each segment, point and gripper command goes one to one into the message.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from raapwaste_msgs.msg import GraspCandidate as GraspCandidateMsg
from raapwaste_msgs.msg import GripperCommand as GripperCommandMsg
from raapwaste_msgs.msg import ManipulationPlan as ManipulationPlanMsg
from raapwaste_msgs.msg import PlanSegment
from raapwaste_msgs.srv import GetPlan
from raapwaste_robots.plans import GripperCommand, Segment
from raapwaste_runtime.stamps import s_to_duration, s_to_time, time_to_s
from raapwaste_scheduler.records import (
    FloatArray,
    GraspCandidate,
    GripperKind,
    ManipulationPlan,
    NoPlan,
    NoPlanKind,
    Stage,
)
from raapwaste_scheduler.scheduler import DecisionStats, start_of_request

DOWN_TOLERANCE = 0.05
"""Largest tilt (1 - |cos|) of a grasp's tool z from straight down that is accepted."""

STAGE_CODES: dict[Stage, int] = {
    Stage.INPUT: GetPlan.Response.STAGE_BAD_REQUEST,
    Stage.WORKSPACE: GetPlan.Response.STAGE_WORKSPACE,
    Stage.TRACKING: GetPlan.Response.STAGE_APPROACH,  # stage (2): approach and tracking
    Stage.APPROACH: GetPlan.Response.STAGE_APPROACH,
    Stage.SYNCHRONISATION: GetPlan.Response.STAGE_SYNCHRONISATION,
    Stage.RETREAT: GetPlan.Response.STAGE_RETREAT,
    Stage.PLACE_POSE: GetPlan.Response.STAGE_PLACE_POSE,
    Stage.PLACE_APPROACH: GetPlan.Response.STAGE_PLACE_MOTION,
    Stage.PRE_PLACE: GetPlan.Response.STAGE_PRE_PLACE,
}
"""Library stage -> GetPlan failed_stage code."""


# -- grasps in -----------------------------------------------------------------------------------

def grasp_from_msg(msg: GraspCandidateMsg) -> GraspCandidate | str:
    """The grasp as a plain record, or why it is unusable (the queue rejects NaN numbers)."""
    try:
        kind = (GripperKind.VACUUM, GripperKind.FINGER)[msg.gripper_type]
    except IndexError:
        return f'object {msg.object_id}: unknown gripper_type {msg.gripper_type}'
    o = msg.pose.orientation
    quat = np.array([o.x, o.y, o.z, o.w])
    norm = float(np.linalg.norm(quat))
    if not math.isfinite(norm) or norm < 1e-6:
        return f'object {msg.object_id}: invalid orientation quaternion'
    rot = Rotation.from_quat(quat / norm).as_matrix()
    if rot[2, 2] > -1.0 + DOWN_TOLERANCE:
        return f'object {msg.object_id}: tool z does not point down (z.z = {rot[2, 2]:.3f})'
    p = msg.pose.position
    return GraspCandidate(
        object_id=int(msg.object_id), material=msg.material, gripper_kind=kind,
        x_m=float(p.x), y_m=float(p.y), z_m=float(p.z),
        yaw_rad=math.atan2(rot[1, 0], rot[0, 0]), t_detect_s=time_to_s(msg.header.stamp),
        opening_m=float(msg.opening_width_m), target_bin=msg.target_bin)


# -- the request ---------------------------------------------------------------------------------

def start_from_request(request: GetPlan.Request, joint_names: Sequence[str],
                       now_s: float) -> tuple[FloatArray, float] | str:
    """:func:`~raapwaste_scheduler.scheduler.start_of_request` of a GetPlan request."""
    state: JointState = request.start_state
    return start_of_request(joint_names, list(state.name), list(state.position),
                            time_to_s(request.start_time), now_s)


def exclusions(csv: str) -> tuple[int, ...] | str:
    """Object ids of ``exclude_object_ids_csv``, or why they do not parse."""
    try:
        return tuple(int(part) for part in csv.split(',') if part.strip())
    except ValueError:
        return f'exclude_object_ids_csv {csv!r}: not comma-separated integers'


def pick_deadlines(request: GetPlan.Request) -> dict[int, float] | str:
    """Object id → the time its grasp must come before (``pick_before_object_ids`` and
    ``pick_before``), or why they are unusable."""
    ids, times = list(request.pick_before_object_ids), list(request.pick_before)
    if len(ids) != len(times):
        return f'{len(ids)} pick_before_object_ids but {len(times)} pick_before times'
    return {int(i): time_to_s(t) for i, t in zip(ids, times, strict=True)}


def releases(request: GetPlan.Request) -> tuple[int, ...]:
    """The object ids of ``release_object_ids``: plans the caller dropped unsorted."""
    return tuple(int(i) for i in request.release_object_ids)


# -- the answer ----------------------------------------------------------------------------------

def gripper_msg(command: GripperCommand) -> GripperCommandMsg:
    return GripperCommandMsg(action=int(command.action), opening_m=float(command.opening_m),
                             pressure_pa=float(command.pressure_pa),
                             max_effort_n=float(command.max_effort_n))


def segment_msg(segment: Segment) -> PlanSegment:
    """One segment: its trajectory stamped with its absolute start time, points timed from its
    own start."""
    trajectory = segment.trajectory
    points = [JointTrajectoryPoint(positions=list(p.positions), velocities=list(p.velocities),
                                   accelerations=list(p.accelerations),
                                   time_from_start=s_to_duration(p.time_from_start_s))
              for p in trajectory.points]
    return PlanSegment(name=segment.name, t_offset=s_to_duration(segment.t_offset_s),
                       trajectory=JointTrajectory(
                           header=Header(stamp=s_to_time(trajectory.start_time_s)),
                           joint_names=list(trajectory.joint_names), points=points),
                       gripper_command_at_end=gripper_msg(segment.gripper_command_at_end))


def pose_msg(conveyor_T_tcp: FloatArray) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in conveyor_T_tcp[:3, 3])
    x, y, z, w = Rotation.from_matrix(conveyor_T_tcp[:3, :3]).as_quat()
    pose.orientation.x, pose.orientation.y = float(x), float(y)
    pose.orientation.z, pose.orientation.w = float(z), float(w)
    return pose


def plan_msg(plan: ManipulationPlan, stamp_s: float) -> ManipulationPlanMsg:
    """The library plan as a ``ManipulationPlan`` message."""
    msg = ManipulationPlanMsg(
        object_id=plan.object_id, material=plan.material, target_bin=plan.target_bin,
        start_time=s_to_time(plan.start_time_s),
        segments=[segment_msg(s) for s in plan.segments],
        initial_gripper_command=gripper_msg(plan.initial_gripper_command),
        predicted_pick_time=s_to_time(plan.t_pick_s),
        predicted_pick_pose=pose_msg(plan.conveyor_T_pick),
        total_duration=s_to_duration(plan.end_time_s - plan.start_time_s),
        rule=plan.rule.upper(), candidates_evaluated=plan.candidates_evaluated)
    msg.header.stamp = s_to_time(stamp_s)
    msg.header.frame_id = 'conveyor'
    return msg


def no_plan_response(answer: NoPlan | str, latency_s: float) -> GetPlan.Response:
    """A reply without a plan: a bad request (a plain reason) or the library's NoPlan."""
    if isinstance(answer, str):
        return GetPlan.Response(has_plan=False, failed_stage=GetPlan.Response.STAGE_BAD_REQUEST,
                                reason=answer, decision_latency_s=latency_s)
    if answer.kind is NoPlanKind.BAD_REQUEST:
        code = GetPlan.Response.STAGE_BAD_REQUEST
    elif answer.kind is NoPlanKind.QUEUE_EMPTY:
        code = GetPlan.Response.STAGE_QUEUE_EMPTY
    else:
        stage = answer.main_stage
        code = GetPlan.Response.STAGE_NONE if stage is None else STAGE_CODES[stage]
    reason = answer.reason
    if answer.failures_by_stage:
        counts = ', '.join(f'{s.value} {n}' for s, n in answer.failures_by_stage.items())
        reason += f'; failures by stage: {counts}'
    if answer.failures:
        reason += f'; e.g. {answer.failures[0].reason}'
    return GetPlan.Response(has_plan=False, failed_stage=code, reason=reason,
                            decision_latency_s=latency_s)


def diagnostics_msg(name: str, stamp_s: float, queue_size: int, stats: DecisionStats | None,
                    failures_total: Counter[str], counters: Counter[str]) -> DiagnosticArray:
    """One status of the scheduler: queue, the last decision, failures by stage, counters."""
    values = {'queue_size': queue_size, **{f'count.{k}': v for k, v in sorted(counters.items())},
              **{f'failures.{k}': v for k, v in sorted(failures_total.items())}}
    if stats is not None:
        values.update({
            'rule': stats.rule, 'last.queue_size': stats.queue_size,
            'last.candidates_evaluated': stats.candidates_evaluated,
            'last.bounds_evaluated': stats.bounds_evaluated,
            'last.plans_verified': stats.plans_verified,
            'last.decision_latency_s': f'{stats.latency_s:.6f}',
            'last.pruned': stats.pruned,
            **{f'last.failures.{s.value}': n for s, n in stats.failures_by_stage.items()}})
    status = DiagnosticStatus(level=DiagnosticStatus.OK, name=name, hardware_id='scheduler',
                              message=f'{queue_size} candidates queued',
                              values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    array = DiagnosticArray(status=[status])
    array.header.stamp = s_to_time(stamp_s)
    return array
