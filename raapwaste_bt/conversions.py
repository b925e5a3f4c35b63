"""Messages ⇄ the sorting tree's plain records. Only this module and node.py know ROS."""

from __future__ import annotations

from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from raapwaste_bt.ports import ExecutionReport, GripperStatus, PickBefore, PlanReply, PlanTicket
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_line.claims import Announcement, Claim
from raapwaste_msgs.action import ExecutePlan
from raapwaste_msgs.msg import (
    ClaimAnnouncement,
    GripperCommand,
    GripperState,
    ManipulationPlan,
    PieceClaim,
    PlanSegment,
)
from raapwaste_msgs.srv import GetPlan
from raapwaste_robots.plans import Trajectory
from raapwaste_runtime.stamps import s_to_duration, s_to_time, time_to_s


def ticket_from_plan(msg: ManipulationPlan) -> PlanTicket:
    """Start, end, end state and grasp time of a plan (``raapwaste_robots.plans.Plan``'s
    ``grasp_time_s``); the message rides along as the payload."""
    start_s = time_to_s(msg.start_time)
    if not msg.segments or not msg.segments[-1].trajectory.points:
        return PlanTicket(int(msg.object_id), start_s, start_s, JointStateSample((), ()), msg)
    last = msg.segments[-1]
    end_point = last.trajectory.points[-1]
    end_s = start_s + time_to_s(last.t_offset) + time_to_s(end_point.time_from_start)
    end_state = JointStateSample(tuple(last.trajectory.joint_names),
                                 tuple(end_point.positions),
                                 tuple(0.0 for _ in end_point.positions), end_s)
    grasp_s = next((start_s + time_to_s(seg.t_offset) + _duration_s(seg)
                    for seg in msg.segments
                    if seg.gripper_command_at_end.action == GripperCommand.ACTION_GRASP),
                   start_s)
    return PlanTicket(int(msg.object_id), start_s, end_s, end_state, msg, grasp_s)


def _duration_s(segment: PlanSegment) -> float:
    points = segment.trajectory.points
    return time_to_s(points[-1].time_from_start) if points else 0.0


def announcement_msg(announcement: Announcement) -> ClaimAnnouncement:
    """A robot's claim announcement, for /raapwaste/line/claims."""
    return ClaimAnnouncement(
        stamp=s_to_time(announcement.stamp_s), robot_id=announcement.robot_id,
        sequence=announcement.sequence,
        claims=[PieceClaim(robot_id=c.robot_id, object_id=c.object_id,
                           predicted_pick=s_to_time(c.pick_t_s),
                           claimed=s_to_time(c.claimed_t_s), committed=c.committed)
                for c in announcement.claims],
        heard_robot_ids=[robot for robot, _ in announcement.heard],
        heard_sequences=[sequence for _, sequence in announcement.heard])


def announcement_from_msg(msg: ClaimAnnouncement) -> Announcement | str:
    """The announcement in ``msg``, or why it is malformed (the book refuses the rest)."""
    if len(msg.heard_robot_ids) != len(msg.heard_sequences):
        return (f'robot {msg.robot_id}: {len(msg.heard_robot_ids)} heard robots but '
                f'{len(msg.heard_sequences)} sequences')
    claims = tuple(Claim(int(c.robot_id), int(c.object_id), time_to_s(c.predicted_pick),
                         time_to_s(c.claimed), bool(c.committed)) for c in msg.claims)
    heard = tuple((int(r), int(q)) for r, q in zip(msg.heard_robot_ids, msg.heard_sequences))
    return Announcement(int(msg.robot_id), time_to_s(msg.stamp), int(msg.sequence), claims,
                        heard)


def plan_request(start_state: JointStateSample, start_time_s: float,
                 exclude_object_ids: tuple[int, ...], pick_before: PickBefore = (),
                 release_object_ids: tuple[int, ...] = ()) -> GetPlan.Request:
    state = JointState(name=list(start_state.names), position=list(start_state.positions),
                       velocity=list(start_state.velocities))
    state.header.stamp = s_to_time(start_time_s)
    return GetPlan.Request(start_state=state, start_time=s_to_time(start_time_s),
                           exclude_object_ids_csv=','.join(str(i) for i in exclude_object_ids),
                           pick_before_object_ids=[i for i, _ in pick_before],
                           pick_before=[s_to_time(t_s) for _, t_s in pick_before],
                           release_object_ids=list(release_object_ids))


def plan_reply(response: GetPlan.Response | None) -> PlanReply:
    if response is None:
        return PlanReply(None, 'the GetPlan call failed')
    if not response.has_plan:
        return PlanReply(None, f'stage {response.failed_stage}: {response.reason}')
    return PlanReply(ticket_from_plan(response.plan))


def execution_report(result: ExecutePlan.Result | None) -> ExecutionReport:
    if result is None:
        return ExecutionReport(Outcome.CONTROLLER_FAILED, 'no result from the executor')
    try:
        outcome = Outcome(result.outcome)
    except ValueError:
        return ExecutionReport(Outcome.CONTROLLER_FAILED, f'unknown outcome {result.outcome}')
    return ExecutionReport(outcome, result.message, result.segments_completed,
                           result.object_held)


def gripper_status(msg: GripperState, now_s: float) -> GripperStatus:
    """The gripper state; a zero stamp counts as ``now_s`` (the time it was received)."""
    return GripperStatus(msg.object_held, int(msg.held_object_id),
                         time_to_s(msg.header.stamp) or now_s)


def single_segment_plan(name: str, trajectory: Trajectory, start_time_s: float
                        ) -> ManipulationPlan:
    """A one-segment plan (e.g. the way home) for the executor."""
    points = [JointTrajectoryPoint(positions=list(p.positions), velocities=list(p.velocities),
                                   time_from_start=s_to_duration(p.time_from_start_s))
              for p in trajectory.points]
    segment = PlanSegment(name=name, trajectory=JointTrajectory(
        joint_names=list(trajectory.joint_names), points=points))
    return ManipulationPlan(start_time=s_to_time(start_time_s), segments=[segment],
                            total_duration=s_to_duration(trajectory.duration_s), rule=name)
