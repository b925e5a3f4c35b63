"""Admissible bounds of the approach: from rest to a state that is already moving.

The approach ends on the tracking's first state, which moves with the belt: each joint must
arrive at the velocity the tracking starts with. A bound that allows any end velocity (see
:func:`~raapwaste_scheduler.trajectory.from_rest_reach`) lets a long move arrive at full speed;
having to slow down to the tracking's speed costs the time of the deceleration, which for the
UR5e (3.1 rad/s, 5 rad/s^2) is up to 0.6 s. These closed forms count it, for many joints and
motions at once, and never over-estimate the time-optimal, jerk-limited motion Ruckig makes.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from raapwaste_robots.model import JointLimits
from raapwaste_scheduler.records import FloatArray


def rest_to_speed_s(distance: FloatArray, speed: FloatArray, limits: JointLimits,
                    distance_tol: float = 0.0, speed_tol: float = 0.0,
                    axis: int = -1) -> FloatArray:
    """A lower bound of each joint's time from rest to ``distance`` away, arriving at
    ``speed`` (joints along ``axis``; NaN where either is NaN).

    The time-optimal motion of a double integrator within the velocity and acceleration
    limits: accelerate, cruise at the velocity limit if it is reached, decelerate to the end
    speed. Jerk and the end acceleration are left out (dropping constraints only shortens the
    optimum, and a synchronised motion is no shorter than its joints' own), and so is the
    backing up an end speed too high for the distance needs: there, only the time to reach
    that speed at all counts. The bound then never decreases with the distance and, at a
    given distance, falls with the end speed up to the speed of accelerating all the way and
    rises after it, so the least value over the tolerances is where it is taken.

    Args:
        distance_tol, speed_tol: ``distance`` and ``speed`` are known to within these
            (closed forms' round-off): the bound holds for every value within them.
    """
    shape = [1] * max(np.ndim(distance), 1)
    shape[axis] = -1
    v_max, a = limits.velocity.reshape(shape), limits.acceleration.reshape(shape)
    sign = np.where(distance < 0.0, -1.0, 1.0)
    with np.errstate(invalid='ignore'):
        d = np.maximum(distance * sign - distance_tol, 0.0)
        v_free = np.minimum(np.sqrt(2.0 * a * d), v_max)  # accelerating all the way
        v = np.clip(np.clip(v_free, speed * sign - speed_tol, speed * sign + speed_tol),
                    -v_max, v_max)
        v_peak = np.sqrt(a * d + 0.5 * v * v)  # accelerate to it, decelerate to v
        peak = (2.0 * v_peak - v) / a
        cruise = (2.0 * v_max - v) / a + (d - (v_max * v_max - 0.5 * v * v) / a) / v_max
        return np.where(v > v_free, v / a, np.where(v_peak <= v_max, peak, cruise))


def late_at_speed(head_rows: FloatArray, start_q: FloatArray, lead_s: FloatArray,
                  reach: FloatArray, limits: JointLimits, weights: tuple[float, float],
                  max_step: float) -> NDArray[np.bool_]:
    """Which of w approaches from rest at ``start_q`` surely arrive after ``lead_s`` at the
    first state of a Cartesian path, whatever its IK, from a robot's ``partial_ik`` rows of the
    path's first three poses.

    The path's IK samples are each the solution nearest the one before, at most ``max_step``
    from it on every joint (else the path fails), and its first velocity is their finite
    difference ``w0 q0 + w1 q1 + w2 q2`` (``w0 + w1 + w2 = 0``, so whole turns drop out). Along
    one row that is known without the IK; a path that leaves its row for another within one
    step could start at another velocity, so a row only counts at speed when no other row is
    within a step of it at either step (known joints only; NaN never separates rows). Per
    row, per joint: beyond reach at any end velocity (:func:`~raapwaste_scheduler.trajectory.
    from_rest_reach`), or slower than ``lead_s`` at the row's end speed
    (:func:`rest_to_speed_s`) with the joint's other whole-turn variant beyond reach. A row
    that is +inf (no solution) holds no path.

    Args:
        head_rows: Shape (3, w, R, dof): the rows of the first three poses.
        reach: Shape (dof, w): how far each joint gets from rest within ``lead_s``.
        weights: ``(w1, w2)``.

    Returns:
        Per approach, True when every row is late (unknown joints and whole turns not
        counted, a micro-unit of round-off allowed on distances, speeds and times).
    """
    # joints first (dof, 3, w, R): reductions over the joints are then passes over whole
    # blocks (a float min or max over a short last axis costs ~10x more)
    by_joint = np.ascontiguousarray(np.moveaxis(head_rows, -1, 0))
    r0, r1, r2 = by_joint[:, 0], by_joint[:, 1], by_joint[:, 2]  # (dof, w, R)
    w1, w2 = weights
    w = len(lead_s)
    with np.errstate(invalid='ignore'):
        d = wrapped(r0 - start_q[:, None, None])
        far = np.abs(d)
        # late at any end velocity, or no path starts on the row (+inf throughout)
        anyway = np.any(far - 1e-6 > reach[:, :, None], axis=0) | \
            (np.min(r0, axis=0) == math.inf)
    # the speed test only for the rows a path could still take in time (few for a robot with
    # many IK branches: the others are far from the start anyway)
    at, row = np.nonzero(~anyway)
    if at.size == 0:
        return np.ones(w, dtype=bool)
    a0, a1, a2 = r0[:, at, row], r1[:, at, row], r2[:, at, row]  # (dof, K)
    with np.errstate(invalid='ignore'):
        s1, s2 = wrapped(a1 - a0), wrapped(a2 - a1)
        speed = w1 * s1 + w2 * (s1 + s2)
        slow = rest_to_speed_s(d[:, at, row], speed, limits, 1e-6, 1e-5, axis=0) > \
            lead_s[at] + 1e-6
        other_turn = 2.0 * math.pi - far[:, at, row] - 1e-6 > reach[:, at]
    # late at speed, or the path cannot stay on the row (no solution at the next poses)
    late_row = np.any(slow & other_turn, axis=0) | (np.min(a1, axis=0) == math.inf) | \
        (np.min(a2, axis=0) == math.inf)
    late = np.bincount(at[~late_row], minlength=w) == 0  # every row late
    pick = late[at]  # the rows of those: is each path sure to stay on its row?
    if r0.shape[2] > 1 and pick.any():  # (with one row there is no other to go to)
        at, row = at[pick], row[pick]
        alone = np.ones(at.size, dtype=bool)
        gone = [np.min(r, axis=0) == math.inf for r in (r0, r1, r2)]  # (w, R)
        for a, b, gone_a, gone_b in ((r0, r1, gone[0], gone[1]), (r1, r2, gone[1], gone[2])):
            with np.errstate(invalid='ignore'):
                apart = np.fmax.reduce(np.abs(wrapped(b[:, at] - a[:, at, row][:, :, None])),
                                       axis=0) > max_step + 1e-6  # (K, to)
            # no path goes to a row without a solution, nor leaves one (it is not there);
            # its own row is the one it stays on
            apart |= gone_b[at] | gone_a[at, row][:, None]
            apart[np.arange(at.size), row] = True
            alone &= np.all(apart, axis=1)
        late[at[~alone]] = False
    return late


def wrapped(d: FloatArray) -> FloatArray:
    """Angles wrapped into [-pi, pi] (the shortest whole-turn variant)."""
    return d - (2.0 * math.pi) * np.round(d * (0.5 / math.pi))
