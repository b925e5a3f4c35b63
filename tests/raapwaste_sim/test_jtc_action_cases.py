"""joint_trajectory_controller's own action tests (Jazzy, ``test_trajectory_actions.cpp``),
case by case, on the sim's controller.

Each test keeps the JTC test's name, parameters, points and expectations. The JTC's test
hardware either copies every command into the state (``perfect``) or keeps the state apart
from the commands (``separate_cmd_and_state_values``: the joints never move, ``stuck`` here).
Its hardware thread runs the controller for 2 s; so does :func:`hardware`. Joints start at
``INITIAL`` (the JTC test's INITIAL_POS_JOINTS).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from raapwaste_sim.controller import (
    ControllerConfig,
    ErrorCode,
    GoalHandle,
    GoalStatus,
    JointTolerance,
    JointTrajectoryController,
    TrajectoryGoal,
)
from raapwaste_sim.trajectory import TrajectoryPoint

JOINTS = ('joint1', 'joint2', 'joint3')
INITIAL = np.array([1.1, 2.1, 3.1])
DT = 0.01  # the JTC test's update period
HARDWARE_S = 2.0


def controller(**config: object) -> JointTrajectoryController:
    ctrl = JointTrajectoryController(JOINTS, ControllerConfig(**config))  # type: ignore[arg-type]
    ctrl.update(0.0, INITIAL)
    return ctrl


def send(ctrl: JointTrajectoryController, points: Sequence[TrajectoryPoint],
         goal_time_tolerance_s: float = 1.0, now_s: float = 0.0,
         **tolerances: object) -> GoalHandle:
    """sendActionGoal: the points, for every joint, with the goal's goal_time_tolerance."""
    goal = TrajectoryGoal(JOINTS, tuple(points), goal_time_tolerance_s=goal_time_tolerance_s,
                          **tolerances)  # type: ignore[arg-type]
    return ctrl.submit(goal, now_s, INITIAL)


def at(t_s: float, positions: Sequence[float],
       velocities: Sequence[float] | None = None) -> TrajectoryPoint:
    return TrajectoryPoint(tuple(positions), t_s,
                           None if velocities is None else tuple(velocities))


def hardware(ctrl: JointTrajectoryController, *, stuck: bool = False,
             until_s: float = HARDWARE_S, from_s: float = 0.0) -> tuple[np.ndarray, int]:
    """The JTC test's hardware loop; the last commanded positions and the feedback count."""
    q, qd = INITIAL.copy(), np.zeros(3)
    command = ctrl.update(from_s, q, qd)
    feedback = 0
    t = from_s
    while t < until_s - 1e-12:
        t += DT
        if not stuck:
            q, qd = command.positions.copy(), command.velocities.copy()
        active = ctrl.active_goal
        command = ctrl.update(t, q, qd)
        feedback += active is not None and active.feedback is not None
    return command.positions, feedback


def result_of(handle: GoalHandle) -> tuple[GoalStatus, ErrorCode]:
    assert handle.result is not None, handle.status
    return handle.status, handle.result.error_code


def test_success_single_point_sendgoal() -> None:
    ctrl = controller(stopped_velocity_tolerance=0.0)
    handle = send(ctrl, [at(0.5, [1.0, 2.0, 3.0])])
    command, _ = hardware(ctrl)
    assert result_of(handle) == (GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL)
    np.testing.assert_allclose(command, [1.0, 2.0, 3.0])  # holding the last position goal


def test_success_single_point_with_velocity_sendgoal() -> None:
    """Departure: the JTC keeps commanding the last point's velocity after success; the sim's
    arm (a position loop with velocity feed-forward) holds the last point at rest instead, as
    the JTC does for a position-only command interface."""
    ctrl = controller(stopped_velocity_tolerance=0.0,
                      allow_nonzero_velocity_at_trajectory_end=True)
    handle = send(ctrl, [at(0.5, [1.0, 2.0, 3.0], [1.0, 1.0, 1.0])])
    command, _ = hardware(ctrl)
    assert result_of(handle) == (GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL)
    np.testing.assert_allclose(command, [1.0, 2.0, 3.0])


def test_success_multi_point_sendgoal() -> None:
    ctrl = controller(stopped_velocity_tolerance=0.0)
    handle = send(ctrl, [at(0.2, [4.0, 5.0, 6.0]), at(0.3, [7.0, 8.0, 9.0])])
    command, feedback = hardware(ctrl)
    assert feedback > 0
    assert result_of(handle) == (GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL)
    np.testing.assert_allclose(command, [7.0, 8.0, 9.0])


def test_success_multi_point_with_velocity_sendgoal() -> None:
    ctrl = controller(stopped_velocity_tolerance=0.0,
                      allow_nonzero_velocity_at_trajectory_end=True)
    handle = send(ctrl, [at(0.2, [4.0, 5.0, 6.0], [1.0, 1.0, 1.0]),
                         at(0.3, [7.0, 8.0, 9.0], [2.0, 2.0, 2.0])])
    command, feedback = hardware(ctrl)
    assert feedback > 0
    assert result_of(handle) == (GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL)
    np.testing.assert_allclose(command, [7.0, 8.0, 9.0])


def test_goal_tolerances_single_point_success() -> None:
    ctrl = controller(goal_position_tolerance=0.1)
    handle = send(ctrl, [at(0.5, [1.0, 2.0, 3.0])])
    command, _ = hardware(ctrl)
    assert result_of(handle) == (GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL)
    np.testing.assert_allclose(command, [1.0, 2.0, 3.0])


def test_goal_tolerances_multi_point_success() -> None:
    ctrl = controller(goal_position_tolerance=0.1)
    handle = send(ctrl, [at(0.2, [4.0, 5.0, 6.0]), at(0.3, [7.0, 8.0, 9.0])])
    command, feedback = hardware(ctrl)
    assert feedback > 0
    assert result_of(handle) == (GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL)
    np.testing.assert_allclose(command, [7.0, 8.0, 9.0])


def test_tolerances_via_actions() -> None:
    """The goal's own tolerances are active for its goal only; the next goal without any runs
    on the defaults again. The JTC reads its active tolerances back; here they show in what a
    path error of 0.15 rad does (defaults 0.1, the goal's 0.2)."""
    ctrl = controller(goal_position_tolerance=0.1, path_position_tolerance=0.1,
                      stopped_velocity_tolerance=0.1)

    def lagging_goal(t0_s: float, **tolerances: object) -> GoalHandle:
        handle = send(ctrl, [at(0.5, [1.0, 2.0, 3.0])], now_s=t0_s, **tolerances)
        command, _ = hardware(ctrl, from_s=t0_s, until_s=t0_s + 0.25)
        ctrl.update(t0_s + 0.25 + DT, command - 0.15)  # 0.15 rad behind the path
        return handle

    defaults = lagging_goal(0.0)
    assert result_of(defaults) == (GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED)
    wide = tuple(JointTolerance(name, position=0.2, velocity=0.3, acceleration=0.4)
                 for name in JOINTS)
    own = lagging_goal(1.0, path_tolerance=wide, goal_time_tolerance_s=2.0)
    assert own.status is GoalStatus.ACTIVE and not own.warnings
    ctrl.cancel(own, INITIAL)
    again = lagging_goal(2.0)
    assert result_of(again) == (GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED)


def test_state_tolerances_fail() -> None:
    ctrl = controller(path_position_tolerance=0.0001)
    handle = send(ctrl, [at(0.0, [4.0, 5.0, 6.0]), at(0.1, [7.0, 8.0, 9.0])])
    command, _ = hardware(ctrl, stuck=True)
    assert result_of(handle) == (GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED)
    np.testing.assert_allclose(command, INITIAL)  # holding the position it stopped at


def test_goal_tolerances_fail() -> None:
    ctrl = controller(goal_position_tolerance=0.1, goal_time_tolerance_s=0.000001)
    handle = send(ctrl, [at(0.0, [4.0, 5.0, 6.0])])
    command, _ = hardware(ctrl, stuck=True)
    assert result_of(handle) == (GoalStatus.ABORTED, ErrorCode.GOAL_TOLERANCE_VIOLATED)
    np.testing.assert_allclose(command, INITIAL)


def test_no_time_from_start_state_tolerance_fail() -> None:
    ctrl = controller(path_position_tolerance=0.0001)
    handle = send(ctrl, [at(0.0, [4.0, 5.0, 6.0])])
    command, _ = hardware(ctrl, stuck=True)
    assert result_of(handle) == (GoalStatus.ABORTED, ErrorCode.PATH_TOLERANCE_VIOLATED)
    np.testing.assert_allclose(command, INITIAL)


def test_cancel_hold_position() -> None:
    ctrl = controller()
    handle = send(ctrl, [at(1.0, [4.0, 5.0, 6.0])], goal_time_tolerance_s=2.0)
    command, _ = hardware(ctrl, until_s=0.5)
    assert ctrl.cancel(handle, command)
    assert result_of(handle) == (GoalStatus.CANCELED, ErrorCode.SUCCESSFUL)
    held = ctrl.update(0.51, command).positions
    np.testing.assert_array_equal(held, command)  # holding the last position


NONZERO_END = [at(0.0, [4.0, 5.0, 6.0], [4.0, 5.0, 6.0]),
               at(0.1, [7.0, 8.0, 9.0], [4.0, 5.0, 6.0])]


def test_allow_nonzero_velocity_at_trajectory_end_true() -> None:
    ctrl = controller(allow_nonzero_velocity_at_trajectory_end=True,
                      stopped_velocity_tolerance=0.0)
    handle = send(ctrl, NONZERO_END)
    assert handle.status is not GoalStatus.REJECTED  # accepted despite the last velocity
    hardware(ctrl)
    assert result_of(handle) == (GoalStatus.SUCCEEDED, ErrorCode.SUCCESSFUL)


@pytest.mark.parametrize('stopped_velocity_tolerance', [0.0, 0.01])
def test_allow_nonzero_velocity_at_trajectory_end_false(
        stopped_velocity_tolerance: float) -> None:
    ctrl = controller(allow_nonzero_velocity_at_trajectory_end=False,
                      stopped_velocity_tolerance=stopped_velocity_tolerance)
    rejected = send(ctrl, NONZERO_END)
    assert rejected.status is GoalStatus.REJECTED
    stopping = [NONZERO_END[0], at(0.1, [7.0, 8.0, 9.0], [0.0, 0.0, 0.0])]
    accepted = send(ctrl, stopping)
    assert accepted.status is GoalStatus.ACTIVE
