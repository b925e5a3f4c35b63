"""Joint trajectories: Ruckig time-optimal motions, Cartesian paths through IK, limit checks.

A :class:`JointSamples` is a trajectory sampled on its own time axis (starting at 0). Ruckig
motions are jerk-limited by construction; Cartesian paths get their derivatives by finite
differences of the IK samples and are checked against the limits.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from ruckig import InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from raapwaste_robots.limits import LIMIT_TOLERANCE, first_limit_violation
from raapwaste_robots.model import JointLimits, RobotModel
from raapwaste_scheduler.records import FloatArray

JERK_TOLERANCE = 0.1
"""Relative slack on jerk limits of finite-differenced Cartesian paths (the estimate is rough)."""


@dataclass(frozen=True, eq=False)
class JointSamples:
    """A sampled joint trajectory: ``t_s`` (n,), ``q``/``qd``/``qdd`` (n, dof), t_s[0] = 0."""

    t_s: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])


def concatenate(parts: Sequence[JointSamples]) -> JointSamples:
    """Consecutive motions as one: each starts where the previous one ends, and that joint
    sample is kept once."""
    if len(parts) == 1:
        return parts[0]
    t_parts, offset = [parts[0].t_s], parts[0].duration_s
    for part in parts[1:]:
        t_parts.append(part.t_s[1:] + offset)
        offset += part.duration_s
    q, qd, qdd = (np.concatenate([getattr(parts[0], a)] + [getattr(p, a)[1:] for p in parts[1:]])
                  for a in ('q', 'qd', 'qdd'))
    return JointSamples(np.concatenate(t_parts), q, qd, qdd)


def smoothstep5(u: FloatArray) -> FloatArray:
    """Quintic 0→1 with zero first and second derivatives at both ends."""
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def smoothstep5_complement_integral(u: FloatArray) -> FloatArray:
    """∫₀ᵘ (1 − smoothstep5(w)) dw; equals 0.5 at u = 1."""
    return u - u ** 4 * (2.5 + u * (-3.0 + u))


def phase_times(durations_s: Sequence[float], dt_s: float) -> FloatArray:
    """Sample times covering consecutive phases, each phase's end exactly on a sample."""
    times = [np.zeros(1)]
    t0 = 0.0
    for duration in durations_s:
        if duration <= 0.0:
            continue
        n = max(2, math.ceil(duration / dt_s - 1e-9))
        times.append(t0 + np.linspace(0.0, duration, n + 1)[1:])
        t0 += duration
    return np.concatenate(times)


class _Otg(threading.local):
    """One Ruckig calculator per thread and DOF count (they are not thread-safe)."""

    def __init__(self) -> None:
        self.by_dof: dict[int, tuple[Ruckig, InputParameter, Trajectory]] = {}

    def get(self, dof: int) -> tuple[Ruckig, InputParameter, Trajectory]:
        if dof not in self.by_dof:
            self.by_dof[dof] = (Ruckig(dof), InputParameter(dof), Trajectory(dof))
        return self.by_dof[dof]


_OTG = _Otg()


def ruckig_motion(q0: FloatArray, q1: FloatArray, limits: JointLimits, dt_s: float,
                  qd1: FloatArray | None = None, qdd1: FloatArray | None = None,
                  straight: bool = False, qd0: FloatArray | None = None,
                  qdd0: FloatArray | None = None) -> JointSamples | str:
    """Time-optimal jerk-limited motion from ``(q0, qd0, qdd0)`` (rest by default) to
    ``(q1, qd1, qdd1)``.

    Args:
        straight: Phase-synchronise the joints so the path is the straight joint-space line
            (what a path planner validated), rest to rest only.
        qd0, qdd0: A moving start (a blended transfer): Ruckig takes any start state within
            the limits.

    Returns:
        The sampled motion, or a reason string when Ruckig cannot make it within limits.
    """
    traj = _calculate(q0, q1, limits, qd1, qdd1, straight, qd0, qdd0)
    if isinstance(traj, str):
        return traj
    dof = len(q0)
    duration = traj.duration
    n = max(2, math.ceil(duration / dt_s - 1e-9))
    t_s = np.linspace(0.0, duration, n + 1)
    q = np.empty((n + 1, dof))
    qd = np.empty((n + 1, dof))
    qdd = np.empty((n + 1, dof))
    for i, t in enumerate(t_s.tolist()):
        q[i], qd[i], qdd[i] = traj.at_time(t)
    return JointSamples(t_s, q, qd, qdd)


def ruckig_duration_s(q0: FloatArray, q1: FloatArray, limits: JointLimits,
                      qd1: FloatArray | None = None, qdd1: FloatArray | None = None,
                      straight: bool = False, qd0: FloatArray | None = None,
                      qdd0: FloatArray | None = None) -> float | str:
    """The duration of :func:`ruckig_motion` (same arguments, same reasons) without sampling
    it: lets a caller reject a motion that is too slow before paying for its samples."""
    traj = _calculate(q0, q1, limits, qd1, qdd1, straight, qd0, qdd0)
    return traj if isinstance(traj, str) else float(traj.duration)


def _calculate(q0: FloatArray, q1: FloatArray, limits: JointLimits, qd1: FloatArray | None,
               qdd1: FloatArray | None, straight: bool, qd0: FloatArray | None = None,
               qdd0: FloatArray | None = None) -> Trajectory | str:
    """The calculated Ruckig trajectory of :func:`ruckig_motion`, or the reason it fails.

    The trajectory is the thread's reusable instance: read it before the next call."""
    dof = len(q0)
    otg, inp, traj = _OTG.get(dof)
    inp.current_position = q0.tolist()
    inp.current_velocity = [0.0] * dof if qd0 is None else qd0.tolist()
    inp.current_acceleration = [0.0] * dof if qdd0 is None else qdd0.tolist()
    inp.target_position = q1.tolist()
    inp.target_velocity = [0.0] * dof if qd1 is None else qd1.tolist()
    inp.target_acceleration = [0.0] * dof if qdd1 is None else qdd1.tolist()
    inp.max_velocity = limits.velocity.tolist()
    inp.max_acceleration = limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    inp.synchronization = Synchronization.Phase if straight else Synchronization.Time
    try:
        result = otg.calculate(inp, traj)
    except (RuckigError, RuntimeError) as exc:  # invalid input, or a numerical failure
        return f'ruckig rejected the input: {exc}'
    if result not in (Result.Working, Result.Finished):
        return f'ruckig failed: {result.name}'
    low, high = _extrema(traj)
    if np.any(low < limits.lower - LIMIT_TOLERANCE) or np.any(high > limits.upper +
                                                              LIMIT_TOLERANCE):
        return 'time-optimal motion leaves the joint position limits'
    return traj


def _extrema(traj: Trajectory) -> tuple[FloatArray, FloatArray]:
    ext = traj.position_extrema
    return np.array([e.min for e in ext]), np.array([e.max for e in ext])


def _floats(q: FloatArray | Sequence[float]) -> list[float]:
    return q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]


def rest_to_rest_bound_s(q0: FloatArray | Sequence[float], q1: FloatArray | Sequence[float],
                         limits: JointLimits) -> float:
    """A lower bound of any rest-to-rest motion's duration (velocity and acceleration limits,
    jerk ignored, each joint alone): max over joints of the bang-coast-bang time."""
    # plain floats: the scheduler's bounds call this for every IK solution of every candidate
    worst = 0.0
    for a, b, v, acc in zip(_floats(q0), _floats(q1), limits.velocity.tolist(),
                            limits.acceleration.tolist()):
        d = abs(b - a)
        t = 2.0 * math.sqrt(d / acc) if d <= v * v / acc else d / v + v / acc
        worst = max(worst, t)
    return worst


def rest_to_rest_bounds_s(q0s: FloatArray, q1: FloatArray, limits: JointLimits) -> FloatArray:
    """:func:`rest_to_rest_bound_s` from each row of ``q0s`` (shape (m, dof)) at once."""
    d = np.abs(q1[None, :] - q0s)
    v, a = limits.velocity, limits.acceleration
    t = np.where(d <= v * v / a, 2.0 * np.sqrt(d / a), d / v + v / a)
    return np.max(t, axis=1)


def min_rest_to_rest_s(q0: FloatArray, q1: FloatArray, limits: JointLimits) -> float:
    """The shortest rest-to-rest motion any path could make: the slowest joint's own
    time-optimal (jerk-limited) duration, from Ruckig."""
    dof = len(q0)
    otg, inp, traj = _OTG.get(dof)
    inp.current_position = q0.tolist()
    inp.current_velocity = inp.current_acceleration = [0.0] * dof
    inp.target_position = q1.tolist()
    inp.target_velocity = inp.target_acceleration = [0.0] * dof
    inp.max_velocity = limits.velocity.tolist()
    inp.max_acceleration = limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    inp.synchronization = Synchronization.Time
    try:
        if otg.calculate(inp, traj) not in (Result.Working, Result.Finished):
            return rest_to_rest_bound_s(q0, q1, limits)
    except (RuckigError, RuntimeError):  # a rare numerical failure: the weaker bound holds
        return rest_to_rest_bound_s(q0, q1, limits)
    return float(max(traj.independent_min_durations))


def min_rest_to_rest_joint_s(distance: FloatArray, limits: JointLimits,
                             axis: int = -1) -> FloatArray:
    """Each joint's own time-optimal jerk-limited rest-to-rest duration over ``|distance|``
    (joints along ``axis``: shape (..., dof) by default), in closed form: Ruckig's independent
    minimum durations (the terms of :func:`min_rest_to_rest_s`, equal to round-off) for many
    motions at once, no call each.

    The symmetric profile accelerates to a peak velocity and back; below the velocity limit
    the peak solves ``d = v_peak * t_acc(v_peak)``, with ``t_acc(v) = 2 sqrt(v / j)`` while the
    acceleration limit is not reached (``v <= a^2 / j``), else ``v / a + a / j``.
    """
    d = np.abs(distance)
    shape = [1] * d.ndim
    shape[axis] = -1
    v, a, j = (x.reshape(shape) for x in (limits.velocity, limits.acceleration, limits.jerk))
    t_acc = np.where(v * j >= a * a, v / a + a / j, 2.0 * np.sqrt(v / j))  # up to full speed
    # per-joint constants once, so each branch is few passes over the distances:
    # cruise d / v + t_acc; short 4 cbrt(d / 2j); middle 2 (v_peak / a + a / j) with
    # v_peak = a / 2 (sqrt((a / j)^2 + 4 d / a) - a / j), i.e. sqrt(...) + a / j
    cruise = d * (1.0 / v) + t_acc
    short = np.cbrt(d * (32.0 / j))  # 4 cbrt(d / 2j) = cbrt(64 d / 2j)
    middle = np.sqrt(d * (4.0 / a) + (a / j) ** 2) + a / j
    return np.where(d >= v * t_acc, cruise, np.where(d <= 2.0 * a ** 3 / (j * j), short,
                                                     middle))


def min_moving_to_rest_joint_s(distance: FloatArray, limits: JointLimits,
                               axis: int = -1) -> FloatArray:
    """A lower bound of each joint's time over ``|distance|`` to rest from *any* start state
    within the limits (joints along ``axis``): at best it already moves at full speed towards
    the goal, cruises, and brakes at full deceleration (jerk ignored, which only shortens it):
    ``d / v + v / 2a`` beyond the braking distance ``v^2 / 2a``, ``sqrt(2 d / a)`` within it.
    Admissible for a motion that starts moving (a blended transfer)."""
    d = np.abs(distance)
    shape = [1] * d.ndim
    shape[axis] = -1
    v, a = (x.reshape(shape) for x in (limits.velocity, limits.acceleration))
    braking = v * v / (2.0 * a)
    return np.where(d >= braking, d / v + v / (2.0 * a), np.sqrt(2.0 * d / a))


def from_rest_bound_s(q0: FloatArray, q1: FloatArray, limits: JointLimits) -> float:
    """A lower bound of any motion from rest at ``q0`` reaching ``q1`` at any velocity."""
    worst = 0.0
    for a, b, v, acc in zip(_floats(q0), _floats(q1), limits.velocity.tolist(),
                            limits.acceleration.tolist()):
        d = abs(b - a)
        t = math.sqrt(2.0 * d / acc) if d <= v * v / (2.0 * acc) else d / v + v / (2.0 * acc)
        worst = max(worst, t)
    return worst


def from_rest_jerk_bound_s(q0: FloatArray, q1: FloatArray, limits: JointLimits) -> float:
    """A lower bound of any motion from rest at ``q0`` reaching ``q1`` at any velocity and
    acceleration, within velocity, acceleration and jerk limits: tighter than
    :func:`from_rest_bound_s` (which ignores jerk) for the short moves of an approach.

    From rest, a joint's acceleration is at most ``min(j t, a)`` and its velocity at most
    ``min(v, v_free(t))``, ``v_free`` the velocity of that acceleration; the distance covered
    by ``t`` is at most the integral of that, so the first time it reaches ``|q1 - q0|``
    bounds every motion's duration from below (each joint alone; the slowest counts)."""
    worst = float(np.max(from_rest_jerk_bounds_s(np.asarray(q1) - np.asarray(q0), limits)))
    # less a micro-unit: the exact test's Ruckig works to round-off, and its target is the
    # same state solved again
    return max(0.0, worst - 1e-9)


def from_rest_jerk_bounds_s(distance: FloatArray, limits: JointLimits,
                            axis: int = -1) -> FloatArray:
    """Each joint's term of :func:`from_rest_jerk_bound_s` over ``|distance|`` (joints along
    ``axis``), for many motions at once (no margin taken off)."""
    d = np.abs(distance)
    shape = [1] * d.ndim
    shape[axis] = -1
    v, a, j = (x.reshape(shape) for x in (limits.velocity, limits.acceleration, limits.jerk))
    t_a = a / j
    v_a = 0.5 * a * t_a
    ramp = np.cbrt(d * (6.0 / j))
    # the velocity limit within the jerk ramp (v <= v_a), or after constant acceleration
    t_v = np.where(v <= v_a, np.sqrt(2.0 * v / j), t_a + (v - v_a) / a)
    s_v = t_v - t_a
    x_a = j * t_a ** 3 / 6.0
    x_v = np.where(v <= v_a, j * t_v ** 3 / 6.0, x_a + v_a * s_v + 0.5 * a * s_v * s_v)
    cruise = t_v + (d - x_v) / v
    with np.errstate(invalid='ignore'):
        accel = t_a + (np.sqrt(v_a * v_a + 2.0 * a * (d - x_a)) - v_a) / a
    return np.where(d > x_v, cruise, np.where((v <= v_a) | (d <= x_a), ramp, accel))


def from_rest_reach(t_s: FloatArray, limits: JointLimits, axis: int = -1) -> FloatArray:
    """The inverse of :func:`from_rest_jerk_bounds_s`: how far each joint (along ``axis``)
    can get from rest within ``t_s`` (shape broadcast against the joints), within its
    velocity, acceleration and jerk limits; a move longer than that takes longer."""
    t = np.maximum(np.asarray(t_s, dtype=float), 0.0)
    shape = [1] * max(t.ndim, 1)
    shape[axis] = -1
    v, a, j = (x.reshape(shape) for x in (limits.velocity, limits.acceleration, limits.jerk))
    t_a = a / j
    v_a = 0.5 * a * t_a
    ramp_only = v <= v_a  # the velocity limit comes within the jerk ramp
    t_r = np.where(ramp_only, np.sqrt(2.0 * v / j), t_a)  # end of the ramp
    t_v = np.where(ramp_only, t_r, t_a + (v - v_a) / a)  # velocity limit reached
    x_r = j * t_r ** 3 / 6.0
    s_v = t_v - t_r
    x_v = x_r + np.where(ramp_only, 0.0, v_a * s_v + 0.5 * a * s_v * s_v)
    s = t - t_r
    return np.where(t <= t_r, j * t ** 3 / 6.0,
                    np.where(t <= t_v, x_r + v_a * s + 0.5 * a * s * s, x_v + v * (t - t_v)))


MAX_IK_STEP_RAD = 0.5
"""The largest joint step between two IK samples of a Cartesian path (a larger one is a branch
change: the path fails); the scheduler's lateness screen relies on it."""


def ik_path(robot: RobotModel, poses: Sequence[FloatArray], q_ref: FloatArray,
            max_step_rad: float = MAX_IK_STEP_RAD, first_known: bool = False
            ) -> FloatArray | str:
    """Joint samples following ``poses``, each the IK solution nearest the previous one.

    Args:
        first_known: ``q_ref`` is the solution of ``poses[0]`` (its nearest IK from itself),
            so that sample is taken as it is rather than solved again.

    Returns a reason when a pose has no solution or the solution jumps (a branch change).
    """
    fast = getattr(robot, 'nearest_ik_path', None)
    if fast is not None:  # the same, in the robot's own number format
        return fast(poses, q_ref, max_step_rad, first_known)  # type: ignore[no-any-return]
    qs = np.empty((len(poses), len(q_ref)))
    q_prev = q_ref
    prev: list[float] = []
    for i, pose in enumerate(poses):
        if first_known and i == 0:
            qs[0] = q_ref
            prev = q_ref.tolist()
            continue
        result = robot.nearest_ik(pose, q_prev)
        if not result.reachable:
            why = result.reason.value if result.reason else 'unreachable'
            return f'no IK at sample {i}/{len(poses)}: {why} {result.detail}'.rstrip()
        q = result.solutions[0]
        values = q.tolist()
        if i > 0:  # plain floats: this runs for every sample of every Cartesian path
            step = max(abs(a - b) for a, b in zip(values, prev))
            if step > max_step_rad:
                return f'IK jumps {step:.2f} at sample {i}'
        qs[i] = q
        q_prev, prev = q, values
    return qs


def start_derivative_weights(t_s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The weights :func:`differentiate` applies at a path's first sample, written out.

    Returns:
        ``w1`` (3, 4): ``w1 @ q[:4]`` are the velocities at samples 0, 1, 2 (second-order
        edge, then central differences on the non-uniform grid of ``t_s``); ``w2`` (3,):
        ``w2 @ qd[:3]`` is the acceleration at sample 0. Only the first four samples count.
    """
    h = np.diff(t_s[:4])
    d1, d2, d3 = (float(v) for v in h)
    edge = [-(2.0 * d1 + d2) / (d1 * (d1 + d2)), (d1 + d2) / (d1 * d2), -d1 / (d2 * (d1 + d2))]

    def central(a: float, b: float) -> list[float]:
        return [-b / (a * (a + b)), (b - a) / (a * b), a / (b * (a + b))]

    w1 = np.array([edge + [0.0], central(d1, d2) + [0.0], [0.0] + central(d2, d3)])
    return w1, np.array(edge)


def differentiate(t_s: FloatArray, q: FloatArray, rest_at_start: bool = False,
                  rest_at_end: bool = False) -> JointSamples:
    """Velocities and accelerations of sampled positions (second-order finite differences).

    ``rest_at_start``/``rest_at_end``: the path is known to start or end at rest (a descent
    from rest above a bin, a lift that decelerates to a stop), so the velocity there is zero
    exactly. The one-sided difference at an end sample extrapolates the steep start or stop of
    the samples next to it (0.08 rad/s at the end of the delta's retreat), and the neighbouring
    segment is at rest there: a jump in velocity between the two. The accelerations stay the
    differences' (the profile's curvature there is real).
    """
    qd = np.gradient(q, t_s, axis=0, edge_order=2)
    qdd = np.gradient(qd, t_s, axis=0, edge_order=2)
    for index, at_rest in ((0, rest_at_start), (-1, rest_at_end)):
        if at_rest:
            qd[index] = 0.0
    return JointSamples(t_s, q, qd, qdd)


def time_scale_needed(samples: JointSamples, limits: JointLimits) -> float:
    """By how much a purely time-scaled path must be slowed down to meet the velocity,
    acceleration and jerk limits (>= 1): they scale as 1/s, 1/s² and 1/s³."""
    rv = float(np.max(np.abs(samples.qd) / limits.velocity))
    ra = float(np.max(np.abs(samples.qdd) / limits.acceleration))
    jerk = np.gradient(samples.qdd, samples.t_s, axis=0)[1:-1]
    rj = float(np.max(np.abs(jerk) / limits.jerk)) if len(jerk) else 0.0
    return max(1.0, rv, math.sqrt(ra), rj ** (1.0 / 3.0))


def limit_violation(samples: JointSamples, limits: JointLimits,
                    check_jerk: bool = False) -> str | None:
    """The first limit the samples break, as a reason, or None (the executor's check,
    :func:`raapwaste_robots.limits.first_limit_violation`, on the samples themselves)."""
    violation = first_limit_violation(samples.q, samples.qd, samples.qdd, limits)
    if violation is not None:
        return f'sample {violation.sample}: {violation.describe()}'
    if check_jerk and len(samples.t_s) > 4:
        jerk = np.gradient(samples.qdd, samples.t_s, axis=0)[1:-1]
        ratio = np.max(np.abs(jerk) / limits.jerk, axis=0)
        if np.any(ratio > 1.0 + JERK_TOLERANCE):
            j = int(np.argmax(ratio))
            return f'joint {j} jerk {ratio[j]:.2f}x its limit'
    return None


def collision_samples(t_s: FloatArray, dt_s: float) -> list[int]:
    """The samples :func:`first_collision` checks: at most ``dt_s`` apart, and the last."""
    picked = [0]
    times = t_s.tolist()
    last = len(times) - 1
    for i in range(1, last + 1):
        # keep a sample when skipping it would leave a gap wider than dt_s
        if i == last or times[i + 1] - times[picked[-1]] > dt_s + 1e-9:
            picked.append(i)
    return picked


def first_collision(is_free: Callable[[FloatArray], bool], t_s: FloatArray, q: FloatArray,
                    dt_s: float) -> float | None:
    """Time of the first colliding sample, checking samples at most ``dt_s`` apart (and the
    last one), or None when all checked samples are free."""
    for i in collision_samples(t_s, dt_s):
        if not is_free(q[i]):
            return float(t_s[i])
    return None
