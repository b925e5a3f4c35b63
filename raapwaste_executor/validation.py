"""Checks a plan before it runs: well formed, within the robot's joint limits, not late,
starting where the robot is."""

from __future__ import annotations

import math

from raapwaste_executor.errors import InvalidPlanError
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_robots.limits import RobotLimits
from raapwaste_robots.plans import GripperAction, Plan, Segment


def validate_plan(plan: Plan) -> None:
    """Raise :class:`InvalidPlanError` naming the first thing malformed in ``plan``."""
    if not plan.segments:
        raise InvalidPlanError('plan has no segments')
    if not math.isfinite(plan.start_time_s):
        raise InvalidPlanError(f'plan start time {plan.start_time_s!r} is not finite')
    _check_gripper_action(plan.initial_gripper_command.action, 'initial_gripper_command')
    names = plan.segments[0].trajectory.joint_names
    previous_offset_s = 0.0
    for index, segment in enumerate(plan.segments):
        where = f'segment {index} ({segment.name!r})'
        if segment.trajectory.joint_names != names:
            raise InvalidPlanError(f'{where}: joint names {segment.trajectory.joint_names} '
                                   f'differ from the first segment\'s {names}')
        if not (math.isfinite(segment.t_offset_s) and segment.t_offset_s >= previous_offset_s):
            raise InvalidPlanError(f'{where}: t_offset {segment.t_offset_s!r} s must be finite '
                                   f'and >= the previous segment\'s {previous_offset_s} s')
        previous_offset_s = segment.t_offset_s
        _check_gripper_action(segment.gripper_command_at_end.action, where)
        _check_segment(segment, where)


def _check_gripper_action(action: int, where: str) -> None:
    if action not in set(GripperAction):
        raise InvalidPlanError(f'{where}: unknown gripper action {action}')


def _check_segment(segment: Segment, where: str) -> None:
    names = segment.trajectory.joint_names
    if not names or len(set(names)) != len(names) or any(not n for n in names):
        raise InvalidPlanError(f'{where}: joint names {names} must be non-empty and unique')
    points = segment.trajectory.points
    if not points:
        raise InvalidPlanError(f'{where}: trajectory has no points')
    previous_t_s = -math.inf
    for i, point in enumerate(points):
        if len(point.positions) != len(names):
            raise InvalidPlanError(f'{where}: point {i} has {len(point.positions)} positions '
                                   f'for {len(names)} joints')
        if point.velocities and len(point.velocities) != len(names):
            raise InvalidPlanError(f'{where}: point {i} has {len(point.velocities)} '
                                   f'velocities for {len(names)} joints')
        values = (point.time_from_start_s, *point.positions, *point.velocities)
        if not all(math.isfinite(v) for v in values):
            raise InvalidPlanError(f'{where}: point {i} has a non-finite value')
        if point.time_from_start_s <= previous_t_s or point.time_from_start_s < 0.0:
            raise InvalidPlanError(f'{where}: point {i} time {point.time_from_start_s} s does '
                                   f'not strictly increase from {previous_t_s} s')
        previous_t_s = point.time_from_start_s


def start_error_rad(plan: Plan, state: JointStateSample) -> float:
    """Largest |first point − measured| over the plan's joints (inf when a joint is missing)."""
    measured = state.position_of()
    first = plan.segments[0].trajectory
    errors = [abs(q - measured[name]) if name in measured else math.inf
              for name, q in zip(first.joint_names, first.points[0].positions, strict=True)]
    return max(errors)


HAND_OVER_TIME_TOLERANCE_S = 1e-3
"""How far a moving hand-over's start may lie from the running plan's end, s: a controller
holds the last point after a trajectory's end, so a moving arm's state at any other time is not
the one predicted."""


def start_velocity_error_rps(plan: Plan, state: JointStateSample) -> float:
    """Largest |first point's velocity − the state's| over the plan's joints; a point or a
    state without velocities counts as at rest (inf when a joint is missing)."""
    measured = dict(zip(state.names, state.velocities or (0.0,) * len(state.names),
                        strict=False))
    first = plan.segments[0].trajectory
    point = first.points[0]
    velocities = point.velocities or (0.0,) * len(point.positions)
    return max(abs(v - measured[name]) if name in measured else math.inf
               for name, v in zip(first.joint_names, velocities, strict=True))


def check_plan(plan: Plan, now_s: float, state: JointStateSample | None,
               start_tolerance_rad: float,
               limits: RobotLimits | None = None,
               start_velocity_tolerance_rps: float = math.inf) -> tuple[Outcome, str] | None:
    """The refusal ``(outcome, reason)`` for a plan that must not start, else None.

    Order: malformed, or beyond ``limits`` (positions, velocities, accelerations:
    :mod:`raapwaste_robots.limits`) → INVALID_PLAN; start time passed → LATE; no state yet, or
    a first point farther than ``start_tolerance_rad`` from ``state`` (MoveIt's
    allowed_start_tolerance), or moving faster or slower than it by more than
    ``start_velocity_tolerance_rps``, or a moving ``state`` predicted for another time than
    the plan's start (a moving hand-over starts at the running plan's end) →
    START_STATE_MISMATCH.
    """
    try:
        validate_plan(plan)
    except InvalidPlanError as err:
        return Outcome.INVALID_PLAN, str(err)
    beyond = limits.violation(plan) if limits is not None else None
    if beyond is not None:
        return Outcome.INVALID_PLAN, f"beyond the robot's limits: {beyond}"
    if now_s > plan.start_time_s:
        return Outcome.LATE, (f'start time {plan.start_time_s:.3f} s passed '
                              f'{now_s - plan.start_time_s:.3f} s ago')
    if state is None:
        return Outcome.START_STATE_MISMATCH, 'no joint state received yet'
    error_rad = start_error_rad(plan, state)
    if error_rad > start_tolerance_rad:
        return Outcome.START_STATE_MISMATCH, (
            f'first point is {error_rad:.4f} rad from the joint state '
            f'(allowed {start_tolerance_rad} rad)')
    error_rps = start_velocity_error_rps(plan, state)
    if error_rps > start_velocity_tolerance_rps:
        return Outcome.START_STATE_MISMATCH, (
            f"first point's velocity is {error_rps:.4f} rad/s from the joint state's "
            f'(allowed {start_velocity_tolerance_rps} rad/s)')
    moving = any(abs(v) > start_velocity_tolerance_rps for v in state.velocities)
    if moving and abs(plan.start_time_s - state.stamp_s) > HAND_OVER_TIME_TOLERANCE_S:
        return Outcome.START_STATE_MISMATCH, (
            f'a moving hand-over must start when the state is predicted, at '
            f'{state.stamp_s:.4f} s, not at {plan.start_time_s:.4f} s')
    return None
