"""Plain-record hand-overs between the packages, as the graph's messages carry them.

In the graph each hand-over is a message: a conversions module turns a library record into a
message, the receiving node's conversions module turns it back into its own library's record.
The headless trial (``raapwaste_launch.headless``) skips the messages; these functions go from
one library's record straight to the next one's, with the same semantics (each says which pair
of conversions it stands for; ``tests/raapwaste_launch/test_headless_conversions.py`` checks
them against the message round trips). No rclpy, no messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from raapwaste_bt.ports import PlanTicket
from raapwaste_executor import records as ex
from raapwaste_perception import grasp as pg
from raapwaste_scheduler import records as sc
from raapwaste_sim import gripper as sg
from raapwaste_sim.controller import TrajectoryGoal
from raapwaste_sim.trajectory import TrajectoryPoint as SimPoint


@dataclass(frozen=True)
class InProcessPlan:
    """What the executor runs: its plan record and, per segment, the controller's goal.

    The goal is made from the planner's own samples (positions, velocities and accelerations),
    as the graph forwards the segment's ``JointTrajectory`` message to the controller unchanged.
    """

    plan: ex.Plan
    goals: tuple[TrajectoryGoal, ...]


# -- detections → grasps → the scheduler's queue ---------------------------------------------

def scheduler_grasp(grasp: pg.GraspCandidate) -> sc.GraspCandidate:
    """``grasp_to_msg`` → ``grasp_from_msg``: the generator's candidate as the queue's record.

    The message carries the yaw as a tool-down quaternion; reading it back wraps the yaw to
    (-pi, pi], which is what is done here.
    """
    x, y, z = grasp.position_m
    yaw = math.atan2(math.sin(grasp.yaw_rad), math.cos(grasp.yaw_rad))
    return sc.GraspCandidate(
        object_id=int(grasp.object_id), material=grasp.material.value,
        gripper_kind=grasp.gripper,
        x_m=float(x), y_m=float(y), z_m=float(z), yaw_rad=yaw, t_detect_s=float(grasp.stamp_s),
        opening_m=float(grasp.opening_m), target_bin=grasp.target_bin)


# -- the scheduler's plan → the tree and the executor -----------------------------------------

def _gripper(command: sc.GripperCommand | None, kind: sc.GripperKind, grip_pressure_pa: float,
             initial: bool = False) -> ex.GripperCommand:
    """``scheduler.conversions.gripper_msg`` → ``executor.conversions.gripper_command_from_msg``:
    the finger gets an opening, the cup a pressure."""
    if command is None or command.action is sc.GripperAction.NONE:
        return ex.GripperCommand(ex.GripperAction.NONE)
    finger = kind is sc.GripperKind.FINGER
    if command.action is sc.GripperAction.CLOSE:
        return ex.GripperCommand(ex.GripperAction.GRASP, 0.0,
                                 0.0 if finger else grip_pressure_pa)
    action = ex.GripperAction.PREPARE if initial else ex.GripperAction.RELEASE
    return ex.GripperCommand(action, command.opening_m if finger else 0.0, 0.0)


def _goal(segment: sc.Segment, joint_names: tuple[str, ...],
          plan_start_s: float) -> TrajectoryGoal:
    """``segment_msg`` → ``trajectory_goal_from_msg``: times from the segment's own start, the
    start time stamped absolute (plan start + offset), so the controller starts it on time."""
    t0 = float(segment.t_s[0])
    points = tuple(SimPoint(positions=tuple(map(float, segment.q[i])),
                            time_from_start_s=float(segment.t_s[i]) - t0,
                            velocities=tuple(map(float, segment.qd[i])),
                            accelerations=tuple(map(float, segment.qdd[i])))
                   for i in range(len(segment.t_s)))
    return TrajectoryGoal(joint_names=joint_names, points=points,
                          start_time_s=plan_start_s + t0)


def executor_plan(plan: sc.ManipulationPlan, joint_names: tuple[str, ...],
                  kind: sc.GripperKind, grip_pressure_pa: float) -> InProcessPlan:
    """``plan_msg`` → ``plan_from_msg``: the scheduler's plan as the executor runs it."""
    segments = []
    for segment in plan.segments:
        t0 = float(segment.t_s[0])
        points = tuple(ex.TrajectoryPoint(float(segment.t_s[i]) - t0,
                                          tuple(map(float, segment.q[i])),
                                          tuple(map(float, segment.qd[i])))
                       for i in range(len(segment.t_s)))
        trajectory = ex.Trajectory(joint_names, points, float(plan.t_start_s) + t0)
        segments.append(ex.Segment(segment.name.value, t0, trajectory,
                                   _gripper(segment.gripper, kind, grip_pressure_pa)))
    record = ex.Plan(int(plan.object_id), float(plan.t_start_s), tuple(segments),
                     _gripper(plan.initial_gripper, kind, grip_pressure_pa, initial=True))
    return InProcessPlan(record, tuple(_goal(s, joint_names, float(plan.t_start_s))
                                       for s in plan.segments))


def ticket(payload: InProcessPlan) -> PlanTicket:
    """``raapwaste_bt.conversions.ticket_from_plan``: start, end and end state of a plan."""
    plan = payload.plan
    start_s = plan.start_time_s
    if not plan.segments or not plan.segments[-1].trajectory.points:
        return PlanTicket(plan.object_id, start_s, start_s, ex.JointStateSample((), ()), payload)
    last = plan.segments[-1]
    end_point = last.trajectory.points[-1]
    end_s = start_s + last.t_offset_s + end_point.time_from_start_s
    end_state = ex.JointStateSample(last.trajectory.joint_names, end_point.positions,
                                    tuple(0.0 for _ in end_point.positions), end_s)
    return PlanTicket(plan.object_id, start_s, end_s, end_state, payload)


def single_segment_plan(name: str, trajectory: ex.Trajectory,
                        start_time_s: float) -> InProcessPlan:
    """``raapwaste_bt.conversions.single_segment_plan`` (e.g. the way home): positions and
    velocities only, as the message the tree sends carries."""
    goal = TrajectoryGoal(joint_names=trajectory.joint_names, points=tuple(
        SimPoint(positions=p.positions, time_from_start_s=p.time_from_start_s,
                 velocities=p.velocities or None) for p in trajectory.points))
    return InProcessPlan(ex.Plan(0, start_time_s, (ex.Segment(name, 0.0, trajectory),)),
                         (goal,))


def hold_goal(joint_names: tuple[str, ...], positions: tuple[float, ...],
              hold_time_s: float) -> TrajectoryGoal:
    """``executor.conversions.hold_trajectory``: one point at rest, starting on receipt."""
    return TrajectoryGoal(joint_names=joint_names, points=(SimPoint(
        positions=positions, time_from_start_s=hold_time_s,
        velocities=tuple(0.0 for _ in positions)),))


# -- the common gripper command → the sim's gripper -------------------------------------------

def sim_gripper_command(command: ex.GripperCommand, kind: sg.GripperKind,
                        grip_pressure_pa: float) -> sg.GripperCommand | None:
    """``gripper_command_to_msg`` → ``sim.conversions.gripper_command_from_msg``: None for
    NONE and for a vacuum's PREPARE (nothing to do)."""
    action = command.action
    if action is ex.GripperAction.NONE:
        return None
    if kind is sg.GripperKind.VACUUM:
        if action is ex.GripperAction.GRASP:
            return sg.GripperCommand.vacuum(command.pressure_pa or grip_pressure_pa)
        if action is ex.GripperAction.RELEASE:
            return sg.GripperCommand.vacuum(max(command.pressure_pa, 0.0))
        return None
    return sg.GripperCommand.finger(command.opening_m,
                                    grasp=action is ex.GripperAction.GRASP)
