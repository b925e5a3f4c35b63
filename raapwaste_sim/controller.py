"""A joint-trajectory controller mirroring ros2_control's joint_trajectory_controller (JTC).

Pure logic: no physics engine and no ROS. The owner (the world) calls :meth:`update` once per
physics step with the measured joint state and drives the joints with the returned command.

Behaviour, as JTC's (Jazzy) with control_msgs FollowJointTrajectory's result codes:

* A goal is rejected (status REJECTED, nothing changes) when its joint names are unknown,
  duplicated or incomplete (INVALID_JOINTS); when it has no points, a point of the wrong size or
  with non-finite values, times that do not strictly increase, a non-zero last velocity, or a
  tolerance below -1 (INVALID_GOAL); when its start time is set and it ended before now
  (OLD_HEADER_TIMESTAMP).
* An accepted goal preempts the active one, which ends ABORTED with INVALID_GOAL. (JTC marks the
  old goal *canceled* with INVALID_GOAL; the error code, which clients act on, is the same.)
* Sampling (Jazzy's ``Trajectory::sample``): a trajectory starts at its ``header.stamp``, or,
  stamp 0, at its first sample (the update at the time of acceptance). Before its first point's
  time the desired state is a spline from the state at acceptance (JTC's
  ``state_before_traj_msg_`` at ``time_before_traj_msg_``; here the last command at the time it
  was made, as JTC with ``open_loop_control`` takes it) to the first point; then the spline
  between the two points around the time; after the last point, the last point. A spline's order
  is what both its ends give: positions only linear, with velocities cubic, with velocities and
  accelerations quintic (the state at acceptance gives all three). A goal accepted after its
  first point's time starts where its trajectory is by then (a jump, as in JTC).
* ``splice_at_start_time`` (ROS 1 JTC's trajectory replacement; Jazzy has no such option): a
  goal stamped to start later, accepted while a trajectory runs, takes over at its start time.
  Until then (or until the running trajectory ends, if earlier) the running trajectory is still
  followed, and the spline to the first point starts from its state there. A segment sent ahead
  of its stamp whose first point is the running trajectory's last one thus continues it exactly,
  where Jazzy's spline from the state at acceptance (over the whole lead) cuts the corner
  (measured on the scheduler's plans sent 0.2 s ahead: UR5e up to 2e-3 rad, delta 0.1 rad).
* While the trajectory runs, each joint's tracking error must stay within its path tolerance,
  else ABORTED with PATH_TOLERANCE_VIOLATED and the controller holds the measured position.
* After the last point's time the joints must come within the goal tolerance, else, once the
  goal time tolerance has passed, ABORTED with GOAL_TOLERANCE_VIOLATED (and hold).
* Cancel ends the goal CANCELED and holds the measured position.
* Tolerances: 0 means the controller's default, -1 unlimited (no check), > 0 the value.

The tracking error checked is measured − the command of the previous update (the state the
drive was asked to reach), which in the kinematic drive is exactly zero until disturbed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from enum import Enum, IntEnum

import numpy as np

from raapwaste_sim.config import check_range
from raapwaste_sim.trajectory import FloatArray, JointState, TrajectoryPoint, sample_segment


class ErrorCode(IntEnum):
    """control_msgs/action/FollowJointTrajectory result error codes."""

    SUCCESSFUL = 0
    INVALID_GOAL = -1
    INVALID_JOINTS = -2
    OLD_HEADER_TIMESTAMP = -3
    PATH_TOLERANCE_VIOLATED = -4
    GOAL_TOLERANCE_VIOLATED = -5


class GoalStatus(Enum):
    """Lifecycle of a goal (action_msgs GoalStatus, minus the transient states)."""

    REJECTED = 'rejected'
    """Never accepted; the result says why."""
    ACTIVE = 'active'
    """Being executed."""
    SUCCEEDED = 'succeeded'
    """Reached the last point within the goal tolerance."""
    ABORTED = 'aborted'
    """Ended by the controller: a tolerance was violated or a new goal preempted it."""
    CANCELED = 'canceled'
    """Ended on the client's request; the controller holds position."""


@dataclass(frozen=True)
class JointTolerance:
    """control_msgs/JointTolerance: 0 = controller default, -1 = unlimited, > 0 = the value."""

    name: str
    position: float = 0.0
    velocity: float = 0.0


@dataclass(frozen=True)
class TrajectoryGoal:
    """A FollowJointTrajectory goal as plain data.

    Attributes:
        joint_names: Order of every point's arrays.
        points: Waypoints with strictly increasing ``time_from_start_s``.
        start_time_s: Sim time of the trajectory start; 0 means "now" (header stamp zero).
        path_tolerance: Per-joint tolerances while moving.
        goal_tolerance: Per-joint tolerances at the end.
        goal_time_tolerance_s: How long after the last point's time the goal tolerance may
            still be reached; 0 = default, -1 = unlimited.
    """

    joint_names: tuple[str, ...]
    points: tuple[TrajectoryPoint, ...]
    start_time_s: float = 0.0
    path_tolerance: tuple[JointTolerance, ...] = ()
    goal_tolerance: tuple[JointTolerance, ...] = ()
    goal_time_tolerance_s: float = 0.0


@dataclass(frozen=True)
class TrajectoryResult:
    """The final answer on a goal."""

    status: GoalStatus
    error_code: ErrorCode
    error_string: str = ''


@dataclass(frozen=True)
class ControllerFeedback:
    """Desired, actual and error at the last update, in the controller's joint order."""

    t_s: float
    desired: JointState
    actual_positions: FloatArray
    error_positions: FloatArray


@dataclass(frozen=True)
class ControllerConfig:
    """Controller defaults (JTC's ``constraints`` parameters); -1 means unlimited."""

    path_position_tolerance: float = -1.0
    path_velocity_tolerance: float = -1.0
    goal_position_tolerance: float = 0.01
    goal_velocity_tolerance: float = -1.0
    goal_time_tolerance_s: float = 0.5
    allow_nonzero_velocity_at_trajectory_end: bool = False
    """JTC's parameter of that name: accept a trajectory that ends moving. Plans are cut into
    segments at the gripper commands, and the tracking segment ends at belt speed; the next
    segment, stamped with its absolute start time, continues from there."""
    splice_at_start_time: bool = False
    """A goal stamped to start later takes over a running trajectory at its start time (ROS 1
    JTC's trajectory replacement) instead of at once (Jazzy): see the module docstring."""

    def __post_init__(self) -> None:
        for name in ('path_position_tolerance', 'path_velocity_tolerance',
                     'goal_position_tolerance', 'goal_velocity_tolerance',
                     'goal_time_tolerance_s'):
            value = getattr(self, name)
            check_range(f'controller.{name}', value, -1.0, 1e6)
            if -1.0 < value <= 0.0:
                raise ValueError(f'controller.{name} = {value}: use -1 (unlimited) or > 0')


class GoalHandle:
    """A goal's live view: its status, feedback and result; only the controller mutates it."""

    def __init__(self, goal_id: int, goal: TrajectoryGoal) -> None:
        self.goal_id = goal_id
        self.goal = goal
        self.status = GoalStatus.ACTIVE
        self.result: TrajectoryResult | None = None
        self.feedback: ControllerFeedback | None = None

    @property
    def done(self) -> bool:
        return self.status is not GoalStatus.ACTIVE

    def _finish(self, status: GoalStatus, code: ErrorCode, text: str) -> None:
        self.status = status
        self.result = TrajectoryResult(status, code, text)


class _GoalRejected(Exception):
    def __init__(self, code: ErrorCode, text: str) -> None:
        super().__init__(text)
        self.code = code
        self.text = text


@dataclass(frozen=True)
class _Before:
    """Where the motion comes from before the first point (JTC's point before the trajectory)."""

    t_s: float  # time_before_traj_msg_ (absolute)
    state: JointState  # state_before_traj_msg_
    kept: _Plan | None = None  # spliced: followed until t_s (then ``state`` is its state there)


@dataclass(frozen=True)
class _Plan:
    """An accepted goal compiled into the controller's joint order."""

    start_time_s: float
    times_s: FloatArray  # the points' times since the start
    states: tuple[JointState, ...]  # one per point
    orders: tuple[int, ...]  # interpolation order of segment i (states[i] -> states[i + 1])
    first_order: int  # order of the spline from the state before to the first point
    before: _Before
    path_position_tol: FloatArray
    path_velocity_tol: FloatArray
    goal_position_tol: FloatArray
    goal_velocity_tol: FloatArray
    goal_time_tol_s: float


class JointTrajectoryController:
    """Executes one trajectory goal at a time over a fixed set of joints.

    Args:
        joint_names: The controlled joints, in the order of every array it returns.
        config: Default tolerances.
    """

    def __init__(self, joint_names: Sequence[str],
                 config: ControllerConfig | None = None) -> None:
        if len(set(joint_names)) != len(joint_names) or not joint_names:
            raise ValueError(f'joint_names must be non-empty and unique, got {joint_names!r}')
        self._names = tuple(joint_names)
        self._config = config or ControllerConfig()
        self._next_id = 0
        self._active: GoalHandle | None = None
        self._plan: _Plan | None = None
        self._hold: JointState | None = None
        self._last_command: JointState | None = None
        self._last_command_s = 0.0  # the time of the update that made the last command
        self._now_s = 0.0  # the time of the current (or last) update

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._names

    @property
    def active_goal(self) -> GoalHandle | None:
        return self._active

    @property
    def last_command(self) -> JointState | None:
        return self._last_command

    def submit(self, goal: TrajectoryGoal, now_s: float,
               measured_positions: Sequence[float] | FloatArray) -> GoalHandle:
        """Validate and accept (or reject) a goal.

        Args:
            goal: The trajectory goal.
            now_s: Current sim time.
            measured_positions: Current joint positions, used when nothing was commanded yet.

        Returns:
            The goal's handle; ``status`` is REJECTED (with ``result``) or ACTIVE.
        """
        handle = GoalHandle(self._next_id, goal)
        self._next_id += 1
        try:
            plan = self._compile(goal, now_s, measured_positions)
        except _GoalRejected as rejection:
            handle._finish(GoalStatus.REJECTED, rejection.code, rejection.text)
            return handle
        if self._active is not None:
            self._active._finish(GoalStatus.ABORTED, ErrorCode.INVALID_GOAL,
                                 f'preempted by goal {handle.goal_id}')
        self._active, self._plan = handle, plan
        return handle

    def cancel(self, handle: GoalHandle, measured_positions: Sequence[float] | FloatArray) -> bool:
        """Cancel ``handle`` if it is the active goal, then hold the measured position.

        Returns:
            True when the goal was active and is now CANCELED.
        """
        if handle is not self._active:
            return False
        handle._finish(GoalStatus.CANCELED, ErrorCode.SUCCESSFUL, 'canceled; holding position')
        self._stop(measured_positions)
        return True

    def hold(self, measured_positions: Sequence[float] | FloatArray) -> None:
        """Abort nothing, forget any trajectory and hold ``measured_positions`` (protective stop).

        The active goal, if any, ends ABORTED with INVALID_GOAL ('stopped').
        """
        if self._active is not None:
            self._active._finish(GoalStatus.ABORTED, ErrorCode.INVALID_GOAL, 'stopped')
        self._stop(measured_positions)

    def update(self, now_s: float, measured_positions: Sequence[float] | FloatArray,
               measured_velocities: Sequence[float] | FloatArray | None = None) -> JointState:
        """Advance to ``now_s``: check tolerances, finish the goal if due, return the command.

        Args:
            now_s: Current sim time.
            measured_positions: Joint positions measured now.
            measured_velocities: Joint velocities measured now (zeros when omitted).

        Returns:
            The desired state to drive the joints to.
        """
        self._now_s = now_s
        q = np.asarray(measured_positions, dtype=np.float64)
        qd = (np.zeros_like(q) if measured_velocities is None
              else np.asarray(measured_velocities, dtype=np.float64))
        if self._hold is None:
            self._hold = self._state_at_rest(q)
        handle, plan = self._active, self._plan
        if handle is None or plan is None:
            return self._command(self._hold)
        reference = self._last_command or plan.before.state
        error = q - reference.positions
        vel_error = qd - reference.velocities
        t = now_s - plan.start_time_s
        t_end = float(plan.times_s[-1])
        desired = self._sample(plan, now_s)
        handle.feedback = ControllerFeedback(now_s, desired, q, error)
        if t <= t_end and (np.any(np.abs(error) > plan.path_position_tol)
                           or np.any(np.abs(vel_error) > plan.path_velocity_tol)):
            worst = int(np.argmax(np.abs(error) - plan.path_position_tol))
            handle._finish(GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED,
                           f'joint {self._names[worst]} error {error[worst]:.4f} exceeds path '
                           f'tolerance {plan.path_position_tol[worst]:.4f} at t = {t:.3f} s')
            return self._stop(q)
        if t >= t_end:
            final = plan.states[-1]
            goal_err = q - final.positions
            if (np.all(np.abs(goal_err) <= plan.goal_position_tol)
                    and (np.all(np.abs(qd - final.velocities) <= plan.goal_velocity_tol)
                         or self._config.allow_nonzero_velocity_at_trajectory_end)):
                handle._finish(GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL, '')
                self._active, self._plan = None, None
                self._hold = JointState(final.positions.copy(), np.zeros_like(q),
                                        np.zeros_like(q))
                return self._command(self._hold)
            if t > t_end + plan.goal_time_tol_s:
                worst = int(np.argmax(np.abs(goal_err) - plan.goal_position_tol))
                handle._finish(GoalStatus.ABORTED, ErrorCode.GOAL_TOLERANCE_VIOLATED,
                               f'joint {self._names[worst]} error {goal_err[worst]:.4f} exceeds '
                               f'goal tolerance {plan.goal_position_tol[worst]:.4f} '
                               f'{t - t_end:.3f} s after the end')
                return self._stop(q)
        return self._command(desired)

    # -- internals -----------------------------------------------------------------------------

    def _command(self, state: JointState) -> JointState:
        self._last_command, self._last_command_s = state, self._now_s
        return state

    def _stop(self, positions: Sequence[float] | FloatArray) -> JointState:
        self._active, self._plan = None, None
        self._hold = self._state_at_rest(positions)
        return self._command(self._hold)

    @staticmethod
    def _state_at_rest(positions: Sequence[float] | FloatArray) -> JointState:
        q = np.array(positions, dtype=np.float64)
        return JointState(q, np.zeros_like(q), np.zeros_like(q))

    @staticmethod
    def _sample(plan: _Plan, now_s: float) -> JointState:
        """The desired state at ``now_s`` (absolute), as JTC's ``Trajectory::sample``."""
        before = plan.before
        if before.kept is not None and now_s < before.t_s:
            return JointTrajectoryController._sample(before.kept, now_s)
        t = now_s - plan.start_time_s  # one time base for every comparison (rounding)
        if t < plan.times_s[0]:
            first_s = plan.start_time_s + float(plan.times_s[0])
            return sample_segment(now_s - before.t_s, first_s - before.t_s, before.state,
                                  plan.states[0], plan.first_order)
        if t >= plan.times_s[-1]:
            return plan.states[-1]
        i = int(np.searchsorted(plan.times_s, t, side='right')) - 1
        return sample_segment(t - plan.times_s[i], plan.times_s[i + 1] - plan.times_s[i],
                              plan.states[i], plan.states[i + 1], plan.orders[i])

    def _state_before(self, start_s: float, now_s: float,
                      measured_positions: Sequence[float] | FloatArray) -> _Before:
        """JTC's point before the trajectory: the last command at its time (the measured state
        at rest before any); spliced, the running trajectory until it hands over."""
        plan = self._plan
        if self._config.splice_at_start_time and plan is not None and start_s > now_s:
            hand_over_s = min(start_s, plan.start_time_s + float(plan.times_s[-1]))
            if hand_over_s > now_s:
                if plan.before.kept is not None and plan.before.t_s <= now_s:
                    # the running plan no longer needs its own predecessor: drop the chain
                    plan = replace(plan, before=replace(plan.before, kept=None))
                return _Before(hand_over_s, self._sample(plan, hand_over_s), plan)
        if self._last_command is not None:
            return _Before(self._last_command_s, self._last_command)
        return _Before(now_s, self._state_at_rest(measured_positions))

    def _compile(self, goal: TrajectoryGoal, now_s: float,
                 measured_positions: Sequence[float] | FloatArray) -> _Plan:
        n = len(self._names)
        names = tuple(goal.joint_names)
        unknown = [name for name in names if name not in self._names]
        if unknown or len(set(names)) != len(names):
            raise _GoalRejected(ErrorCode.INVALID_JOINTS,
                                f'unknown or duplicated joints {unknown or list(names)}; '
                                f'controller joints are {list(self._names)}')
        missing = [name for name in self._names if name not in names]
        if missing:
            raise _GoalRejected(ErrorCode.INVALID_JOINTS,
                                f'incomplete goal: joints {missing} missing (partial goals are '
                                'not allowed)')
        if not goal.points:
            raise _GoalRejected(ErrorCode.INVALID_GOAL, 'the trajectory has no points')
        perm = [names.index(name) for name in self._names]
        times: list[float] = []
        states: list[JointState] = []
        point_orders: list[int] = []
        previous_t = -math.inf
        for k, point in enumerate(goal.points):
            t = float(point.time_from_start_s)
            if not math.isfinite(t) or t < 0.0 or t <= previous_t:
                raise _GoalRejected(ErrorCode.INVALID_GOAL,
                                    f'point {k}: time_from_start {t} s does not strictly '
                                    f'increase (previous {previous_t} s)')
            previous_t = t
            state, order = self._point_state(k, point, n, perm)
            times.append(t)
            states.append(state)
            point_orders.append(order)
        last = goal.points[-1]
        if (not self._config.allow_nonzero_velocity_at_trajectory_end
                and last.velocities is not None and any(v != 0.0 for v in last.velocities)):
            raise _GoalRejected(ErrorCode.INVALID_GOAL,
                                f'the last point has non-zero velocities {list(last.velocities)}')
        # Stamp 0: JTC starts at the first sample, the next update, which runs at now_s.
        start_time = now_s if goal.start_time_s == 0.0 else float(goal.start_time_s)
        if goal.start_time_s != 0.0 and start_time + times[-1] < now_s:
            raise _GoalRejected(ErrorCode.OLD_HEADER_TIMESTAMP,
                                f'the trajectory ended at {start_time + times[-1]:.3f} s, before '
                                f'now ({now_s:.3f} s)')
        cfg = self._config
        return _Plan(
            start_time_s=start_time, times_s=np.array(times), states=tuple(states),
            # a spline's order is what both its ends give; the state before gives everything
            orders=tuple(map(min, point_orders[:-1], point_orders[1:])),
            first_order=point_orders[0],
            before=self._state_before(start_time, now_s, measured_positions),
            path_position_tol=self._tolerances(goal.path_tolerance, 'position',
                                               cfg.path_position_tolerance),
            path_velocity_tol=self._tolerances(goal.path_tolerance, 'velocity',
                                               cfg.path_velocity_tolerance),
            goal_position_tol=self._tolerances(goal.goal_tolerance, 'position',
                                               cfg.goal_position_tolerance),
            goal_velocity_tol=self._tolerances(goal.goal_tolerance, 'velocity',
                                               cfg.goal_velocity_tolerance),
            goal_time_tol_s=_resolve(goal.goal_time_tolerance_s, cfg.goal_time_tolerance_s,
                                     'goal_time_tolerance'))

    @staticmethod
    def _point_state(k: int, point: TrajectoryPoint, n: int,
                     perm: list[int]) -> tuple[JointState, int]:
        fields = {'positions': point.positions, 'velocities': point.velocities,
                  'accelerations': point.accelerations}
        arrays: dict[str, FloatArray] = {}
        for field_name, values in fields.items():
            if values is None or (field_name != 'positions' and len(values) == 0):
                continue
            arr = np.asarray(values, dtype=np.float64)
            if arr.shape != (n,) or not np.all(np.isfinite(arr)):
                raise _GoalRejected(ErrorCode.INVALID_GOAL,
                                    f'point {k}: {field_name} must be {n} finite values, got '
                                    f'{list(values)}')
            arrays[field_name] = arr[perm]
        pos = arrays['positions']
        vel = arrays.get('velocities')
        acc = arrays.get('accelerations')
        order = 1 if vel is None else (3 if acc is None else 5)
        zeros = np.zeros(n)
        return JointState(pos, zeros if vel is None else vel, zeros if acc is None else acc), order

    def _tolerances(self, given: tuple[JointTolerance, ...], kind: str,
                    default: float) -> FloatArray:
        values = np.full(len(self._names), _resolve(0.0, default, kind))
        for tol in given:
            if tol.name not in self._names:
                raise _GoalRejected(ErrorCode.INVALID_JOINTS,
                                    f'tolerance for unknown joint {tol.name!r}')
            values[self._names.index(tol.name)] = _resolve(getattr(tol, kind), default,
                                                           f'{tol.name} {kind}')
        return values


def _resolve(value: float, default: float, what: str) -> float:
    """0 → default, -1 → inf, > 0 → value (JTC's tolerance convention)."""
    if not math.isfinite(value) or (value < 0.0 and value != -1.0):
        raise _GoalRejected(ErrorCode.INVALID_GOAL,
                            f'{what} tolerance {value} is invalid: use 0 (default), -1 '
                            '(unlimited) or > 0')
    if value == 0.0:
        value = default
    return math.inf if value == -1.0 else float(value)
