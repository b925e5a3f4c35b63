"""Joint trajectories against a robot's joint limits: one check for the planner and the executor.

The planner tests its samples before it emits a plan (``raapwaste_scheduler``), the executor
tests every plan before anything moves (``raapwaste_executor.validation``), with the same
function, so the planner never emits what the executor refuses.

Checked per joint and point: the position within ``[lower, upper]``; the velocity and the
acceleration the point gives (when it gives them) within their limits; and, between consecutive
points (across segments too), the mean velocity the positions imply, and the mean acceleration
the velocities imply, within the limits; points at one instant (a segment's start and the end
before it, :data:`SAME_INSTANT_S`) must agree in position and, within a servo period's
acceleration, in velocity. The implied figures catch a plan that says nothing of
its speed: 3 rad in 1 ms is 3,000 rad/s whatever its velocities claim. Tolerances are relative
(:data:`LIMIT_TOLERANCE` on the limits, for round-off of sampled time-optimal profiles) plus an
absolute :data:`POSITION_TOLERANCE` on positions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from raapwaste_robots.model import JointLimits, RobotModel
from raapwaste_robots.plans import Plan

LIMIT_TOLERANCE = 1e-6
"""Relative slack on the velocity and acceleration limits."""
POSITION_TOLERANCE = 1e-6
"""Slack on the position limits and on the implied motion between points, rad or m."""

SAME_INSTANT_S = 1e-6
"""Points closer in time than this are one instant: a segment's first point and the one before
it. ROS stamps round to nanoseconds and a segment's offset plus its points' times round on
their own, so 'the same time' is seldom exactly equal once a plan has crossed DDS."""
SERVO_PERIOD_S = 1e-3
"""At one instant the velocity may step by what the acceleration limit gives in a servo period
(a drive's cycle); more is a jump the arm cannot make."""

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class LimitViolation:
    """One limit broken: at ``sample`` (or between it and the next, when ``between``)."""

    sample: int
    joint: int
    quantity: str
    value: float
    limit: float
    between: bool = False

    def describe(self, names: Sequence[str] = ()) -> str:
        joint = names[self.joint] if self.joint < len(names) else f'{self.joint}'
        return f'joint {joint} {self.quantity} {self.value:.4f} beyond its limit {self.limit}'


def first_limit_violation(q: FloatArray, qd: FloatArray | None, qdd: FloatArray | None,
                          limits: JointLimits,
                          t_s: FloatArray | None = None) -> LimitViolation | None:
    """The first limit broken by samples ``(n, joints)``, or None.

    Args:
        q: Positions, one row a sample.
        qd: Velocities, or None.
        qdd: Accelerations, or None.
        limits: Per joint, in the columns' order.
        t_s: The samples' times, strictly increasing: the motion between them is checked too.
    """
    for bad, bound in ((q < limits.lower - POSITION_TOLERANCE, limits.lower),
                       (q > limits.upper + POSITION_TOLERANCE, limits.upper)):
        if np.any(bad):
            i, j = (int(v) for v in np.argwhere(bad)[0])
            return LimitViolation(i, j, 'position', float(q[i, j]), float(bound[j]))
    checks: list[tuple[str, FloatArray | None, FloatArray, FloatArray, bool]] = [
        ('velocity', qd, limits.velocity, np.zeros(1), False),
        ('acceleration', qdd, limits.acceleration, np.zeros(1), False)]
    if t_s is not None and len(t_s) > 1:
        dt = np.diff(t_s)[:, None]
        slack = POSITION_TOLERANCE / dt
        checks.append(('mean velocity to the next point', np.diff(q, axis=0) / dt,
                       limits.velocity, slack, True))
        if qd is not None:
            checks.append(('mean acceleration to the next point', np.diff(qd, axis=0) / dt,
                           limits.acceleration, slack, True))
    for quantity, values, bound, slack_values, between in checks:
        if values is None or values.size == 0:
            continue
        over = np.abs(values) > bound * (1.0 + LIMIT_TOLERANCE) + slack_values
        if np.any(over):
            i, j = (int(v) for v in np.argwhere(over)[0])
            return LimitViolation(i, j, quantity, float(values[i, j]), float(bound[j]),
                                  between)
    return None


def plan_limit_violation(plan: Plan, joint_names: Sequence[str],
                         limits: JointLimits) -> str | None:
    """The first limit ``plan`` breaks, as a reason naming the segment, point, joint, value
    and limit, or None.

    Args:
        plan: Any well-formed plan (``raapwaste_executor.validation.validate_plan``); its
            segments may order the joints differently from the model.
        joint_names: The robot's joints, in the order of ``limits``.
        limits: The robot's joint limits.
    """
    times, positions, velocities, accelerations, where = [], [], [], [], []
    for index, segment in enumerate(plan.segments):
        names = segment.trajectory.joint_names
        if sorted(names) != sorted(joint_names):
            return (f'segment {index} ({segment.name!r}): joints {list(names)} are not the '
                    f"robot's {list(joint_names)}")
        perm = [names.index(name) for name in joint_names]
        for k, point in enumerate(segment.trajectory.points):
            times.append(segment.t_offset_s + point.time_from_start_s)
            positions.append([point.positions[p] for p in perm])
            velocities.append([point.velocities[p] for p in perm] if point.velocities else None)
            accelerations.append([point.accelerations[p] for p in perm]
                                 if point.accelerations else None)
            where.append(f'segment {index} ({segment.name!r}) point {k}')
    if not times:
        return None
    t = np.array(times)
    q = np.array(positions, dtype=np.float64)
    qd, qdd = _full(velocities), _full(accelerations)
    # A segment begins where the one before ends, at the same instant: the same state, or a
    # jump (in position, or in velocity beyond what a servo period allows).
    same_time = np.flatnonzero(np.diff(t) <= SAME_INSTANT_S) + 1
    for i in same_time:
        jump = np.abs(q[i] - q[i - 1])
        if np.any(jump > POSITION_TOLERANCE):
            j = int(np.argmax(jump))
            return (f'{where[i]}: joint {joint_names[j]} jumps {q[i, j] - q[i - 1, j]:.4f} '
                    f'from {where[i - 1]} at the same time')
        if qd is not None:
            step = np.abs(qd[i] - qd[i - 1]) - limits.acceleration * SERVO_PERIOD_S
            if np.any(step > 0.0):
                j = int(np.argmax(step))
                return (f'{where[i]}: joint {joint_names[j]} velocity jumps '
                        f'{qd[i, j] - qd[i - 1, j]:.4f} from {where[i - 1]} at the same time '
                        f'(allowed {limits.acceleration[j] * SERVO_PERIOD_S:.4f} in a servo '
                        f'period)')
    kept = np.setdiff1d(np.arange(len(t)), same_time)
    violation = first_limit_violation(q[kept], None if qd is None else qd[kept],
                                      None if qdd is None else qdd[kept], limits, t[kept])
    if violation is None:
        return None
    at = where[kept[violation.sample]]
    if violation.between:
        at = f'{at} to the next'
    return f'{at}: {violation.describe(joint_names)}'


@dataclass(frozen=True)
class RobotLimits:
    """A robot's joints and their limits: what a plan for it is checked against."""

    joint_names: tuple[str, ...]
    limits: JointLimits

    @classmethod
    def of(cls, model: RobotModel) -> RobotLimits:
        return cls(tuple(model.joint_names), model.limits)

    def violation(self, plan: Plan) -> str | None:
        """:func:`plan_limit_violation` of ``plan`` against these limits."""
        return plan_limit_violation(plan, self.joint_names, self.limits)


def _full(rows: list[list[float] | None]) -> FloatArray | None:
    """The rows as an array when every point gives them, else None (not checked)."""
    if not rows or any(row is None for row in rows):
        return None
    return np.array(rows, dtype=np.float64)
