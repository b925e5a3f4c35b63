"""Where a blended transfer takes over from the lift: every joint state the lift can be in
there, and lower bounds of the transfer from that state to rest above the bin.

The lift is a Cartesian path solved sample by sample, each sample the IK solution nearest the
one before and within :data:`~raapwaste_scheduler.trajectory.MAX_IK_STEP_RAD` of it; its
velocities and accelerations are finite differences of those samples
(:func:`~raapwaste_scheduler.trajectory.differentiate`). So, without solving the lift's whole
path, the state at its take-over sample ``k`` is one of a few: from each IK solution of that
pose, through the solutions of the poses next to it that are within a step of it (the
samples ``k - 1`` and ``k + 1`` for the velocity, ``k - 2`` and ``k + 2`` too for the
acceleration), differentiated with the same function over that window. The bounds take the
least over those states, so they hold for whichever the lift takes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from raapwaste_robots.model import JointLimits
from raapwaste_scheduler import bounds
from raapwaste_scheduler import trajectory as tj
from raapwaste_scheduler.records import FloatArray

SPEED_TOL_RPS = 1e-4
"""How far the velocity of the lift's samples, solved along the path, may differ from the
finite difference of the same poses' IK solutions solved alone (round-off), rad/s."""
DURATION_TOL_S = 1e-6
"""How far Ruckig's duration from the lift's state may move with the state's round-off, s."""


@dataclass(frozen=True, eq=False)
class LiftState:
    """A joint state the lift can be in at its take-over sample; NaN where unknown."""

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray


def lift_states(solutions: Callable[[int], Sequence[FloatArray]], k: int, t_s: FloatArray,
                multi_turn: NDArray[np.bool_], reach: int) -> tuple[LiftState, ...]:
    """Every state the lift of samples ``t_s`` can be in at sample ``k``.

    Args:
        solutions: Every IK solution of the lift's pose at a sample index.
        multi_turn: The joints whose IK solutions a whole turn apart are the same pose.
        reach: How many samples on each side to solve: 0 gives positions only, 1 the
            velocities too, 2 the accelerations as well (where the window stays inside the
            lift, away from its rest at the end: its finite differences differ there).

    At the lift's last sample it stands still: velocity and acceleration 0. A solution without
    a neighbour within a step on either side gets a NaN velocity (no lift passes through it;
    the bounds count it at its best); NaN is also what a state's unsolved parts are.
    """
    last = len(t_s) - 1
    reach = min(reach, 1) if not 2 <= k <= last - 2 else min(reach, 2)
    if k == last or reach == 0:  # (a solution a turn from another adds nothing here)
        at_k = tuple(solutions(k))
        if not at_k:
            return ()
        still = np.zeros_like(at_k[0]) if k == last else np.full_like(at_k[0], math.nan)
        return tuple(LiftState(q, still, still) for q in at_k)
    here = _distinct(solutions(k), multi_turn)
    if not here:
        return ()
    around = {i: np.array(_distinct(solutions(i), multi_turn)).reshape(-1, len(here[0]))
              for i in range(k - reach, k + reach + 1) if i != k}
    # the finite differences at the window's centre are linear in its samples: their weights,
    # from the very function the lift is differentiated with
    basis = tj.differentiate(t_s[k - reach:k + reach + 1], np.eye(2 * reach + 1))
    weights_qd, weights_qdd = basis.qd[reach], basis.qdd[reach]
    # windows: (windows, samples, dof), unwrapped along each; origin: its solution of here
    windows, origin = np.array(here)[:, None, :], np.arange(len(here))
    for offset in range(1, reach + 1):
        windows, origin = _grown(windows, origin, around[k - offset], around[k + offset],
                                 multi_turn)
    qds = np.einsum('s,wsj->wj', weights_qd, windows)
    qdds = np.einsum('s,wsj->wj', weights_qdd, windows) if reach == 2 else \
        np.full_like(qds, math.nan)
    states = [LiftState(here[o], qd, qdd) for o, qd, qdd in zip(origin.tolist(), qds, qdds)]
    # a solution no lift passes: its velocity unknown
    unknown = np.full(len(here[0]), math.nan)
    states += [LiftState(here[o], unknown, unknown)
               for o in sorted(set(range(len(here))) - set(origin.tolist()))]
    return tuple(states)


def _grown(windows: FloatArray, origin: NDArray[np.intp], before: FloatArray,
           after: FloatArray, multi_turn: NDArray[np.bool_]
           ) -> tuple[FloatArray, NDArray[np.intp]]:
    """Each window (windows, samples, dof) one sample longer at both ends, once for every
    solution before its first sample and after its last within a step of it; a window
    without one on either side ends there."""
    ends = []
    for edge, solutions in ((windows[:, 0], before), (windows[:, -1], after)):
        step = solutions[None, :, :] - edge[:, None, :]  # (windows, solutions, dof)
        step = np.where(multi_turn, bounds.wrapped(step), step)
        near = np.max(np.abs(step), axis=2) <= tj.MAX_IK_STEP_RAD + 1e-6
        ends.append((near, edge[:, None, :] + step))
    (near_b, at_b), (near_a, at_a) = ends
    # every (window, solution before, solution after) within a step on both sides
    w, b, a = np.nonzero(near_b[:, :, None] & near_a[:, None, :])
    grown = np.concatenate([at_b[w, b][:, None], windows[w], at_a[w, a][:, None]], axis=1)
    return grown, origin[w]


def _distinct(qs: Sequence[FloatArray], multi_turn: NDArray[np.bool_]) -> list[FloatArray]:
    """The solutions less those a whole turn of a multi-turn joint from one before (the same
    pose; the bounds count both ways round anyway)."""
    if not qs:
        return []
    arr = np.array(qs)
    key = np.round(np.where(multi_turn, bounds.wrapped(arr), arr), 9)
    first = np.unique(key, axis=0, return_index=True)[1]
    return [qs[i] for i in sorted(first.tolist())]


def jerk_free_bounds_s(states: Sequence[LiftState], q_above: FloatArray, limits: JointLimits,
                       multi_turn: NDArray[np.bool_]) -> FloatArray:
    """Per state, a lower bound of any motion from it to rest at ``q_above`` (each joint
    alone, from its position and velocity; jerk and the start acceleration left out, and a
    multi-turn joint may go either way round; at any velocity where it is unknown)."""
    qs = np.array([s.q for s in states])
    qd = np.array([s.qd for s in states])
    d = np.where(multi_turn, bounds.wrapped(q_above - qs), q_above - qs)
    if np.all(np.isnan(qd)):  # positions only: the nearer way round is the faster
        return np.max(tj.min_moving_to_rest_joint_s(d, limits), axis=-1)
    turn = np.where(multi_turn, 2.0 * math.pi, math.nan)
    return np.max(joint_times_s(d, qd, limits, turn), axis=-1)


def joint_times_s(d: FloatArray, qd: FloatArray, limits: JointLimits, turn: FloatArray,
                  axis: int = -1) -> FloatArray:
    """Per joint, a lower bound of the time to rest ``d`` away from a state moving at ``qd``
    (NaN: at any velocity), going either way round where ``turn`` is a whole turn (NaN: one
    way only); joints along ``axis``."""
    shape = [1] * np.ndim(d)
    shape[axis] = -1
    turn = turn.reshape(shape)
    with np.errstate(invalid='ignore'):
        # backwards, the motion runs from rest to the state at the negated velocity: the same
        # distance and speed with both signs flipped
        times = np.fmin.reduce([bounds.rest_to_speed_s(way, qd, limits, 1e-6, SPEED_TOL_RPS,
                                                       axis)
                                for way in (d, d - np.sign(d) * turn)])
    unknown = np.isnan(times)
    times[unknown] = tj.min_moving_to_rest_joint_s(d, limits, axis)[unknown]
    return times


def row_velocities(before: FloatArray, here: FloatArray, after: FloatArray,
                   t_s: FloatArray) -> FloatArray:
    """The lift's velocity at a sample from a robot's ``partial_ik`` rows (m, rows, dof) of
    that pose and the poses of the samples around it (times ``t_s``, three), row by row:
    where a row's neighbours within a step on either side are only the same row of the next
    pose (so the lift, if it passes the row, goes on along it), their finite difference; NaN
    where that is not sure or a joint is not fixed."""
    apart = []
    with np.errstate(invalid='ignore'):  # inf - inf: a branch without solution
        for other in (before, after):
            # (m, rows here, rows there): does any known joint differ by more than a step?
            gap = np.abs(bounds.wrapped(other[:, None, :, :] - here[:, :, None, :]))
            apart.append(np.fmax.reduce(gap, axis=-1) > tj.MAX_IK_STEP_RAD + 1e-6)
        window = np.stack([here + bounds.wrapped(before - here), here,
                           here + bounds.wrapped(after - here)])
        qd = tj.differentiate(t_s, window).qd[1]
    rows = here.shape[1]
    eye = np.eye(rows, dtype=bool)
    # alone: every other row is apart, and the same row is near (else no lift passes it)
    sure = np.all(apart[0] | eye, axis=2) & np.all(apart[1] | eye, axis=2) & \
        ~apart[0][:, eye] & ~apart[1][:, eye]
    qd[~sure] = math.nan
    return qd


def transfer_bound_s(states: Sequence[LiftState], q_above: FloatArray, limits: JointLimits,
                     multi_turn: NDArray[np.bool_]) -> float:
    """A lower bound of the transfer from whichever of ``states`` the lift is in to rest at
    ``q_above``: Ruckig's own time-optimal duration from each state whose acceleration is
    known (the blended transfer is exactly that motion, and its fallback, the rest of the lift
    then rest to rest, is a motion from the same state, no shorter), the jerk-free bound of
    the others (:func:`jerk_free_bounds_s`: at any velocity where that is unknown too).
    States are tried in order of their jerk-free bound, and stop once that bound exceeds the
    best so far.

    A multi-turn joint's state is taken at the whole turn nearest the bin; the turns further
    away count at their jerk-free bound (a turn or more of one joint)."""
    if not states:
        return 0.0
    free = jerk_free_bounds_s(states, q_above, limits, multi_turn)
    if all(np.isnan(state.qdd).any() for state in states):
        return float(np.min(free))
    best = math.inf
    for i in np.argsort(free).tolist():
        if free[i] >= best:
            break
        state = states[i]
        if np.any(np.isnan(state.qdd)):
            best = min(best, float(free[i]))
            continue
        toward = np.where(multi_turn, q_above - bounds.wrapped(q_above - state.q), state.q)
        duration = tj.ruckig_duration_s(toward, q_above, limits, qd0=state.qd, qdd0=state.qdd)
        if isinstance(duration, str):  # Ruckig cannot start there: the draft falls back
            best = min(best, float(free[i]))
            continue
        best = min(best, max(float(free[i]), duration - DURATION_TOL_S),
                   _other_turns_s(state, q_above, limits, multi_turn))
    return best


def _other_turns_s(state: LiftState, q_above: FloatArray, limits: JointLimits,
                   multi_turn: NDArray[np.bool_]) -> float:
    """A lower bound of the transfer from ``state`` with some multi-turn joint a whole turn
    further from the bin than its nearest (+inf without multi-turn joints)."""
    if not np.any(multi_turn):
        return math.inf
    d = bounds.wrapped(q_above - state.q)
    far = np.where(d >= 0.0, d - 2.0 * math.pi, d + 2.0 * math.pi)
    times = joint_times_s(far, state.qd, limits, np.full_like(far, math.nan))
    return float(np.min(times[multi_turn]))
