"""A joint-trajectory controller mirroring ros2_control's joint_trajectory_controller (JTC).

Pure logic: no physics engine and no ROS. The owner (the world) calls :meth:`update` once per
physics step with the measured joint state and drives the joints with the returned command.

Behaviour, as JTC's (Jazzy) with control_msgs FollowJointTrajectory's result codes:

* A goal is rejected at goal response (status REJECTED, no result is sent, the reason is logged
  in JTC's words, nothing changes) when its joints are not the controller's (partial goals are
  not allowed), it has no joint names or no points, it has a non-zero stamp and ended before now,
  names a joint the controller lacks, its times do not strictly increase, a point's positions,
  velocities or accelerations are not one value per joint, or its last point has a non-zero
  velocity (unless ``allow_nonzero_velocity_at_trajectory_end``). Beyond JTC, the sim also
  rejects duplicated joint names and non-finite values, which JTC passes to the hardware.
* Tolerances (control_msgs/JointTolerance): 0 means the controller's default, -1 no check, > 0
  the value. A goal whose tolerances name an unknown joint or hold a value below -1 is not
  refused: the reason is logged (:attr:`GoalHandle.warnings`) and the controller's defaults are
  used for the whole goal, as JTC does. The controller's own defaults follow JTC's
  ``constraints`` parameters: 0 = not checked; the goal velocity is checked against
  ``stopped_velocity_tolerance``; ``goal_time`` 0 waits for the goal tolerance indefinitely.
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
* While the trajectory runs, each joint's error (desired − measured, positions and velocities,
  as JTC's feedback ``error``) must stay within its path tolerance, else ABORTED with
  PATH_TOLERANCE_VIOLATED and the controller holds the measured position.
* After the last point's time the joints must come within the goal tolerance, else, once the
  goal time tolerance has passed, ABORTED with GOAL_TOLERANCE_VIOLATED (and hold).
* Cancel ends the goal CANCELED and holds the measured position.

Acceleration tolerances are carried but not checked: the sim's joints, like most hardware
interfaces, report no acceleration state.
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
    acceleration: float = 0.0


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
    """Desired, actual and error (desired − actual) at the last update, as JTC's feedback, in
    the controller's joint order (positions and velocities)."""

    t_s: float
    desired: JointState
    actual: JointState
    error: JointState


@dataclass(frozen=True)
class ControllerConfig:
    """Controller defaults, as JTC's parameters of the same names; Jazzy's values by default.

    The tolerances are JTC's ``constraints``: ``path_position_tolerance`` its
    ``<joint>.trajectory``, ``goal_position_tolerance`` its ``<joint>.goal`` (0 = not checked),
    ``stopped_velocity_tolerance`` the goal velocity, ``goal_time_tolerance_s`` its ``goal_time``
    (0 = the goal tolerance is waited for indefinitely).
    """

    path_position_tolerance: float = 0.0
    goal_position_tolerance: float = 0.0
    stopped_velocity_tolerance: float = 0.01
    goal_time_tolerance_s: float = 0.0
    allow_nonzero_velocity_at_trajectory_end: bool = False
    """JTC's parameter of that name: accept a trajectory that ends moving. Plans are cut into
    segments at the gripper commands, and the tracking segment ends at belt speed; the next
    segment, stamped with its absolute start time, continues from there."""
    splice_at_start_time: bool = False
    """A goal stamped to start later takes over a running trajectory at its start time (ROS 1
    JTC's trajectory replacement) instead of at once (Jazzy): see the module docstring."""

    def __post_init__(self) -> None:
        for name in ('path_position_tolerance', 'goal_position_tolerance',
                     'stopped_velocity_tolerance', 'goal_time_tolerance_s'):
            check_range(f'controller.{name}', getattr(self, name), 0.0, 1e6)


class GoalHandle:
    """A goal's live view: its status, feedback and result; only the controller mutates it."""

    def __init__(self, goal_id: int, goal: TrajectoryGoal) -> None:
        self.goal_id = goal_id
        self.goal = goal
        self.status = GoalStatus.ACTIVE
        self.result: TrajectoryResult | None = None
        self.feedback: ControllerFeedback | None = None
        self.warnings: tuple[str, ...] = ()
        """What the controller logged on accepting the goal (tolerances it did not take)."""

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


class _BadTolerances(Exception):
    """The goal's tolerances cannot be taken: JTC logs it and uses its defaults."""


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
            plan, handle.warnings = self._compile(goal, now_s, measured_positions)
        except _GoalRejected as rejection:
            handle._finish(GoalStatus.REJECTED, rejection.code, rejection.text)
            return handle
        if self._active is not None:
            self._active._finish(GoalStatus.ABORTED, ErrorCode.INVALID_GOAL,
                                 'Current goal cancelled due to new incoming action.')
        self._active, self._plan = handle, plan
        return handle

    def cancel(self, handle: GoalHandle, measured_positions: Sequence[float] | FloatArray) -> bool:
        """Cancel ``handle`` if it is the active goal, then hold the measured position.

        Returns:
            True when the goal was active and is now CANCELED.
        """
        if handle is not self._active:
            return False
        handle._finish(GoalStatus.CANCELED, ErrorCode.SUCCESSFUL,
                       'Canceling active action goal because cancel callback received.')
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
        t = now_s - plan.start_time_s
        t_end = float(plan.times_s[-1])
        desired = self._sample(plan, now_s)
        error = desired.positions - q
        vel_error = desired.velocities - qd
        handle.feedback = ControllerFeedback(
            now_s, desired, JointState(q, qd, np.zeros_like(q)),
            JointState(error, vel_error, np.zeros_like(q)))
        if t <= t_end and (np.any(np.abs(error) > plan.path_position_tol)
                           or np.any(np.abs(vel_error) > plan.path_velocity_tol)):
            worst = int(np.argmax(np.abs(error) - plan.path_position_tol))
            handle._finish(GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED,
                           f'Aborted due to path tolerance violation: joint '
                           f'{self._names[worst]} error {error[worst]:.4f} (tolerance '
                           f'{plan.path_position_tol[worst]:.4f}) at t = {t:.3f} s')
            return self._stop(q)
        if t >= t_end:
            final = plan.states[-1]
            goal_err = final.positions - q
            velocity_ok = (self._config.allow_nonzero_velocity_at_trajectory_end
                           or np.all(np.abs(final.velocities - qd) <= plan.goal_velocity_tol))
            if np.all(np.abs(goal_err) <= plan.goal_position_tol) and velocity_ok:
                handle._finish(GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL,
                               'Goal successfully reached!')
                self._active, self._plan = None, None
                self._hold = JointState(final.positions.copy(), np.zeros_like(q),
                                        np.zeros_like(q))
                return self._command(self._hold)
            if t > t_end + plan.goal_time_tol_s:
                worst = int(np.argmax(np.abs(goal_err) - plan.goal_position_tol))
                handle._finish(GoalStatus.ABORTED, ErrorCode.GOAL_TOLERANCE_VIOLATED,
                               f'Aborted due to goal_time_tolerance exceeding by '
                               f'{t - t_end - plan.goal_time_tol_s:.6f} seconds: joint '
                               f'{self._names[worst]} error {goal_err[worst]:.4f} (tolerance '
                               f'{plan.goal_position_tol[worst]:.4f})')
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
                 measured_positions: Sequence[float] | FloatArray
                 ) -> tuple[_Plan, tuple[str, ...]]:
        """The goal compiled, and what was logged about it; JTC's checks in JTC's order."""
        n = len(self._names)
        names = tuple(goal.joint_names)
        if len(names) != n:
            raise _GoalRejected(ErrorCode.INVALID_JOINTS,
                                "Joints on incoming trajectory don't match the controller "
                                'joints.')
        if not goal.points:
            raise _GoalRejected(ErrorCode.INVALID_GOAL, 'Empty trajectory received.')
        # Stamp 0: JTC starts at the first sample, the next update, which runs at now_s.
        start_time = now_s if goal.start_time_s == 0.0 else float(goal.start_time_s)
        last_t = float(goal.points[-1].time_from_start_s)
        if goal.start_time_s != 0.0 and start_time + last_t < now_s:
            raise _GoalRejected(ErrorCode.OLD_HEADER_TIMESTAMP,
                                f'Received trajectory with non-zero start time '
                                f'({start_time:.6f}) that ends in the past '
                                f'({start_time + last_t:.6f})')
        for name in names:
            if name not in self._names:
                raise _GoalRejected(ErrorCode.INVALID_JOINTS,
                                    f"Incoming joint {name} doesn't match the controller's "
                                    'joints.')
        if len(set(names)) != n:
            raise _GoalRejected(ErrorCode.INVALID_JOINTS,
                                f'Incoming trajectory names a joint twice: {list(names)}')
        perm = [names.index(name) for name in self._names]
        times: list[float] = []
        states: list[JointState] = []
        point_orders: list[int] = []
        previous_t = -math.inf
        for k, point in enumerate(goal.points):
            t = float(point.time_from_start_s)
            if not math.isfinite(t) or t < 0.0 or t <= previous_t:
                raise _GoalRejected(ErrorCode.INVALID_GOAL,
                                    f'Time between points {k - 1} and {k} is not strictly '
                                    f'increasing, it is {previous_t:f} and {t:f} respectively')
            previous_t = t
            state, order = self._point_state(k, point, n, perm)
            times.append(t)
            states.append(state)
            point_orders.append(order)
        last = goal.points[-1]
        if not self._config.allow_nonzero_velocity_at_trajectory_end and last.velocities:
            for name, v in zip(names, last.velocities):
                if abs(v) > _FLOAT_EPSILON:
                    raise _GoalRejected(ErrorCode.INVALID_GOAL,
                                        f'Velocity of last trajectory point of joint {name} '
                                        f'is not zero: {v:.15f}')
        cfg = self._config
        defaults = (np.full(n, _unchecked(cfg.path_position_tolerance)), np.full(n, math.inf),
                    np.full(n, _unchecked(cfg.goal_position_tolerance)),
                    np.full(n, _unchecked(cfg.stopped_velocity_tolerance)),
                    _unchecked(cfg.goal_time_tolerance_s))
        warnings: tuple[str, ...] = ()
        try:
            tolerances = self._tolerances(goal, defaults)
        except _BadTolerances as bad:
            tolerances, warnings = defaults, (f'{bad}; using the default tolerances',)
        path_pos, path_vel, goal_pos, goal_vel, goal_time = tolerances
        plan = _Plan(
            start_time_s=start_time, times_s=np.array(times), states=tuple(states),
            # a spline's order is what both its ends give; the state before gives everything
            orders=tuple(map(min, point_orders[:-1], point_orders[1:])),
            first_order=point_orders[0],
            before=self._state_before(start_time, now_s, measured_positions),
            path_position_tol=path_pos, path_velocity_tol=path_vel,
            goal_position_tol=goal_pos, goal_velocity_tol=goal_vel, goal_time_tol_s=goal_time)
        return plan, warnings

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

    def _tolerances(self, goal: TrajectoryGoal, defaults: _Tolerances) -> _Tolerances:
        """The goal's tolerances over ``defaults``, by control_msgs' convention.

        Raises:
            _BadTolerances: a tolerance names an unknown joint or is below -1 (or not finite).
        """
        path_pos, path_vel, goal_pos, goal_vel = (d.copy() for d in defaults[:4])
        goal_time = defaults[4]
        for given, position, velocity in ((goal.path_tolerance, path_pos, path_vel),
                                          (goal.goal_tolerance, goal_pos, goal_vel)):
            for tol in given:
                if tol.name not in self._names:
                    raise _BadTolerances(f'tolerance for unknown joint {tol.name!r}')
                i = self._names.index(tol.name)
                position[i] = _resolve(tol.position, position[i], f'{tol.name} position')
                velocity[i] = _resolve(tol.velocity, velocity[i], f'{tol.name} velocity')
                _resolve(tol.acceleration, math.inf, f'{tol.name} acceleration')
        goal_time = _resolve(goal.goal_time_tolerance_s, goal_time, 'goal time')
        return path_pos, path_vel, goal_pos, goal_vel, goal_time


_FLOAT_EPSILON = 1.1920928955078125e-07
"""std::numeric_limits<float>::epsilon(): JTC's threshold for a non-zero end velocity."""

_Tolerances = tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]
"""Path position and velocity, goal position and velocity (per joint), goal time (s)."""


def _unchecked(value: float) -> float:
    """A controller default: 0 = not checked (inf), else the value (JTC's parameters)."""
    return math.inf if value == 0.0 else float(value)


def _resolve(value: float, default: float, what: str) -> float:
    """0 → default, -1 → no check (inf), > 0 → value (control_msgs' tolerance convention).

    Raises:
        _BadTolerances: ``value`` is below -1, between -1 and 0, or not finite.
    """
    if not math.isfinite(value) or (value < 0.0 and value != -1.0):
        raise _BadTolerances(f'{what} tolerance {value} is illegal (0 default, -1 no check, '
                             '> 0 the value)')
    if value == 0.0:
        return float(default)
    return math.inf if value == -1.0 else float(value)
