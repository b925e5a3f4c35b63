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

from raapwaste_bt.ports import PlanTicket
from raapwaste_perception import grasp as pg
from raapwaste_robots.model import JointStateSample
from raapwaste_robots.plans import GripperAction, GripperCommand, Plan, Segment, Trajectory
from raapwaste_scheduler import records as sc
from raapwaste_sim import gripper as sg
from raapwaste_sim.controller import TrajectoryGoal
from raapwaste_sim.trajectory import TrajectoryPoint as SimPoint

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


# -- the plan → the tree and the controller ----------------------------------------------------

def ticket(plan: Plan) -> PlanTicket:
    """``raapwaste_bt.conversions.ticket_from_plan``: start, end and end state of a plan; the
    plan rides along as the payload."""
    state = JointStateSample((), ())
    if plan.segments and plan.segments[-1].trajectory.points:
        positions = plan.end_positions
        state = JointStateSample(plan.segments[-1].trajectory.joint_names, positions,
                                 tuple(0.0 for _ in positions), plan.end_time_s)
    return PlanTicket(plan.object_id, plan.start_time_s, plan.end_time_s, state, plan,
                      plan.grasp_time_s)


def single_segment_plan(name: str, trajectory: Trajectory, start_time_s: float) -> Plan:
    """``raapwaste_bt.conversions.single_segment_plan`` (e.g. the way home)."""
    return Plan(0, start_time_s, (Segment(name, 0.0, trajectory),))


def controller_goal(segment: Segment) -> TrajectoryGoal:
    """``segment_msg`` → ``trajectory_goal_from_msg`` (the executor forwards the segment's
    trajectory to the controller unchanged): its stamp, and points with what they carry."""
    trajectory = segment.trajectory
    return TrajectoryGoal(joint_names=trajectory.joint_names, points=tuple(
        SimPoint(positions=p.positions, time_from_start_s=p.time_from_start_s,
                 velocities=p.velocities or None, accelerations=p.accelerations or None)
        for p in trajectory.points), start_time_s=trajectory.start_time_s)


def hold_goal(joint_names: tuple[str, ...], positions: tuple[float, ...],
              hold_time_s: float) -> TrajectoryGoal:
    """``executor.conversions.hold_trajectory``: one point at rest, starting on receipt."""
    return TrajectoryGoal(joint_names=joint_names, points=(SimPoint(
        positions=positions, time_from_start_s=hold_time_s,
        velocities=tuple(0.0 for _ in positions)),))


# -- the common gripper command → the sim's gripper -------------------------------------------

def sim_gripper_command(command: GripperCommand, kind: sg.GripperKind,
                        grip_pressure_pa: float) -> sg.GripperCommand | None:
    """``gripper_command_to_msg`` → ``sim.conversions.gripper_command_from_msg``: None for
    NONE and for a vacuum's PREPARE (nothing to do)."""
    action = command.action
    if action is GripperAction.NONE:
        return None
    if kind is sg.GripperKind.VACUUM:
        if action is GripperAction.GRASP:
            return sg.GripperCommand.vacuum(command.pressure_pa or grip_pressure_pa)
        if action is GripperAction.RELEASE:
            return sg.GripperCommand.vacuum(max(command.pressure_pa, 0.0))
        return None
    return sg.GripperCommand.finger(command.opening_m,
                                    grasp=action is GripperAction.GRASP)
