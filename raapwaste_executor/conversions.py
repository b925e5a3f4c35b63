"""Messages ⇄ the executor's plain records and the one plan record (:mod:`raapwaste_robots.plans`).
The only module here that knows raapwaste_msgs."""

from __future__ import annotations

from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from raapwaste_executor.errors import InvalidPlanError
from raapwaste_executor.machine import Feedback, PlanExecution
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_msgs.action import ExecutePlan
from raapwaste_msgs.msg import GripperCommand as GripperCommandMsg
from raapwaste_msgs.msg import ManipulationPlan
from raapwaste_robots.plans import (
    GripperAction,
    GripperCommand,
    Plan,
    Segment,
    Trajectory,
    TrajectoryPoint,
)
from raapwaste_runtime.stamps import s_to_duration, time_to_s


def gripper_command_from_msg(msg: GripperCommandMsg) -> GripperCommand:
    """Raises InvalidPlanError for an unknown action code."""
    try:
        action = GripperAction(msg.action)
    except ValueError as err:
        raise InvalidPlanError(f'unknown gripper action {msg.action}') from err
    return GripperCommand(action, msg.opening_m, msg.pressure_pa, msg.max_effort_n)


def gripper_command_to_msg(command: GripperCommand) -> GripperCommandMsg:
    return GripperCommandMsg(action=int(command.action), opening_m=float(command.opening_m),
                             pressure_pa=float(command.pressure_pa),
                             max_effort_n=float(command.max_effort_n))


def trajectory_from_msg(msg: JointTrajectory) -> Trajectory:
    points = tuple(TrajectoryPoint(time_to_s(p.time_from_start), tuple(p.positions),
                                   tuple(p.velocities), tuple(p.accelerations))
                   for p in msg.points)
    return Trajectory(tuple(msg.joint_names), points, time_to_s(msg.header.stamp))


def plan_from_msg(msg: ManipulationPlan) -> Plan:
    """The plan as plain values (checking it is the machine's job, except action codes)."""
    segments = tuple(Segment(s.name, time_to_s(s.t_offset), trajectory_from_msg(s.trajectory),
                             gripper_command_from_msg(s.gripper_command_at_end))
                     for s in msg.segments)
    return Plan(int(msg.object_id), time_to_s(msg.start_time), segments,
                gripper_command_from_msg(msg.initial_gripper_command))


def joint_state_from_msg(msg: JointState, now_s: float) -> JointStateSample:
    """A JointState; a zero stamp counts as ``now_s``."""
    stamp_s = time_to_s(msg.header.stamp) or now_s
    velocities = tuple(msg.velocity) if len(msg.velocity) == len(msg.name) else ()
    return JointStateSample(tuple(msg.name), tuple(msg.position), velocities, stamp_s)


def hold_trajectory(joint_names: tuple[str, ...], positions: tuple[float, ...],
                    hold_time_s: float) -> JointTrajectory:
    """A one-point trajectory that holds ``positions`` (starts on receipt)."""
    point = JointTrajectoryPoint(positions=list(positions), velocities=[0.0] * len(positions),
                                 time_from_start=s_to_duration(hold_time_s))
    return JointTrajectory(joint_names=list(joint_names), points=[point])


def feedback_msg(feedback: Feedback) -> ExecutePlan.Feedback:
    return ExecutePlan.Feedback(segment=feedback.segment, segment_index=feedback.segment_index,
                                tracking_error_rad=float(min(feedback.tracking_error_rad, 1e9)),
                                time_to_start_s=float(feedback.time_to_start_s))


def result_msg(outcome: Outcome, message: str, execution: PlanExecution | None = None
               ) -> ExecutePlan.Result:
    result = ExecutePlan.Result(outcome=int(outcome), message=message)
    if execution is not None:
        result.segments_completed = execution.segments_completed
        result.object_held = execution.object_held
    return result
