"""The trajectory controller mirrors joint_trajectory_controller: each rejection and abort."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_sim.controller import (
    ControllerConfig, ErrorCode, GoalStatus, JointTolerance, JointTrajectoryController,
    TrajectoryGoal)
from raapwaste_sim.trajectory import TrajectoryPoint

JOINTS = ('a', 'b')
DT = 1.0 / 240.0


def point(t: float, a: float, b: float, va: float | None = None,
          vb: float | None = None) -> TrajectoryPoint:
    vel = None if va is None else (va, vb if vb is not None else 0.0)
    return TrajectoryPoint(positions=(a, b), time_from_start_s=t, velocities=vel)


def goal(*points: TrajectoryPoint, **kwargs: object) -> TrajectoryGoal:
    return TrajectoryGoal(joint_names=JOINTS, points=tuple(points), **kwargs)  # type: ignore


def run(ctrl: JointTrajectoryController, t0: float, t1: float, offset: float = 0.0,
        q: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """Kinematic loop: measured = previous command (+ offset); returns (t, last command)."""
    t = t0
    command = np.zeros(2) if q is None else q
    while t < t1 - 1e-12:
        command = ctrl.update(t, command + offset).positions
        t += DT
    return t, command


@pytest.fixture
def ctrl() -> JointTrajectoryController:
    return JointTrajectoryController(JOINTS)


def test_goal_is_followed_and_succeeds(ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(1.0, 0.5, -0.5, 0.2, 0.0), point(2.0, 1.0, 0.0, 0.0, 0.0)),
                         0.0, [0.0, 0.0])
    assert handle.status is GoalStatus.ACTIVE
    _, command = run(ctrl, 0.0, 2.1)
    assert handle.status is GoalStatus.SUCCEEDED
    assert handle.result is not None and handle.result.error_code is ErrorCode.SUCCESSFUL
    np.testing.assert_allclose(command, [1.0, 0.0], atol=1e-9)


def test_points_are_interpolated_through(ctrl: JointTrajectoryController) -> None:
    ctrl.submit(goal(point(1.0, 0.5, 0.0, 0.0, 0.0), point(2.0, 1.0, 0.0, 0.0, 0.0)),
                0.0, [0.0, 0.0])
    command = ctrl.update(0.0, [0.0, 0.0])
    np.testing.assert_allclose(command.positions, [0.0, 0.0])
    middle = ctrl.update(1.0, command.positions)
    np.testing.assert_allclose(middle.positions, [0.5, 0.0], atol=1e-9)
    halfway = ctrl.update(1.5, middle.positions)
    assert 0.5 < halfway.positions[0] < 1.0


def test_joint_order_of_goal_is_mapped(ctrl: JointTrajectoryController) -> None:
    reordered = TrajectoryGoal(joint_names=('b', 'a'),
                               points=(TrajectoryPoint((2.0, 1.0), 1.0),))
    ctrl.submit(reordered, 0.0, [0.0, 0.0])
    _, command = run(ctrl, 0.0, 1.2)
    np.testing.assert_allclose(command, [1.0, 2.0])


def test_quintic_segment_meets_boundary_states() -> None:
    from raapwaste_sim.trajectory import JointState, sample_segment
    start = JointState(np.array([0.0]), np.array([1.0]), np.array([0.5]))
    end = JointState(np.array([2.0]), np.array([0.0]), np.array([0.0]))
    for order in (3, 5):
        s0 = sample_segment(0.0, 2.0, start, end, order)
        s1 = sample_segment(2.0, 2.0, start, end, order)
        np.testing.assert_allclose([s0.positions[0], s0.velocities[0]], [0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose([s1.positions[0], s1.velocities[0]], [2.0, 0.0], atol=1e-12)
    s1 = sample_segment(2.0, 2.0, start, end, 5)
    assert abs(sample_segment(0.0, 2.0, start, end, 5).accelerations[0] - 0.5) < 1e-12
    assert abs(s1.accelerations[0]) < 1e-12


@pytest.mark.parametrize(('joint_names', 'why'), [
    (('a', 'c'), 'unknown'),
    (('a',), 'incomplete'),
    (('a', 'a'), 'duplicated'),
])
def test_bad_joint_names_are_rejected_as_invalid_joints(
        ctrl: JointTrajectoryController, joint_names: tuple[str, ...], why: str) -> None:
    positions = tuple(0.0 for _ in joint_names)
    handle = ctrl.submit(TrajectoryGoal(joint_names, (TrajectoryPoint(positions, 1.0),)),
                         0.0, [0.0, 0.0])
    assert handle.status is GoalStatus.REJECTED, why
    assert handle.result is not None and handle.result.error_code is ErrorCode.INVALID_JOINTS


@pytest.mark.parametrize(('bad_goal', 'why'), [
    (goal(), 'no points'),
    (goal(point(1.0, 0, 0), point(1.0, 1, 1)), 'equal times'),
    (goal(point(2.0, 0, 0), point(1.0, 1, 1)), 'decreasing times'),
    (goal(point(1.0, 0, 0, 0.1, 0.0)), 'last velocity not zero'),
    (goal(TrajectoryPoint((0.0,), 1.0)), 'wrong size'),
    (goal(TrajectoryPoint((0.0, float('nan')), 1.0)), 'nan'),
    (goal(point(1.0, 0, 0), path_tolerance=(JointTolerance('a', position=-2.0),)),
     'tolerance below -1'),
])
def test_malformed_goals_are_rejected_as_invalid_goal(
        ctrl: JointTrajectoryController, bad_goal: TrajectoryGoal, why: str) -> None:
    handle = ctrl.submit(bad_goal, 0.0, [0.0, 0.0])
    assert handle.status is GoalStatus.REJECTED, why
    assert handle.result is not None and handle.result.error_code is ErrorCode.INVALID_GOAL


def test_trajectory_that_already_ended_is_rejected(ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(1.0, 1, 1), start_time_s=5.0), 10.0, [0.0, 0.0])
    assert handle.result is not None
    assert handle.result.error_code is ErrorCode.OLD_HEADER_TIMESTAMP


def test_rejected_goal_leaves_active_goal_running(ctrl: JointTrajectoryController) -> None:
    first = ctrl.submit(goal(point(1.0, 1, 1)), 0.0, [0.0, 0.0])
    ctrl.submit(goal(), 0.1, [0.0, 0.0])
    assert first.status is GoalStatus.ACTIVE and ctrl.active_goal is first


def test_new_goal_preempts_the_old_one_as_invalid_goal(ctrl: JointTrajectoryController) -> None:
    first = ctrl.submit(goal(point(2.0, 1, 1)), 0.0, [0.0, 0.0])
    t, command = run(ctrl, 0.0, 1.0)
    second = ctrl.submit(goal(point(1.0, -1, -1)), t, command)
    assert first.status is GoalStatus.ABORTED
    assert first.result is not None and first.result.error_code is ErrorCode.INVALID_GOAL
    assert second.status is GoalStatus.ACTIVE
    # Smooth: the new trajectory starts at the last command, not at a jump.
    next_command = ctrl.update(t, command).positions
    np.testing.assert_allclose(next_command, command, atol=1e-9)
    run(ctrl, t, t + 1.2, q=command)
    assert second.status is GoalStatus.SUCCEEDED


def test_path_tolerance_violation_aborts_and_holds(ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(2.0, 1, 1),
                              path_tolerance=(JointTolerance('a', position=0.05),)),
                         0.0, [0.0, 0.0])
    run(ctrl, 0.0, 0.5)
    disturbed = np.array([0.3, 0.0])
    held = ctrl.update(0.5, disturbed)
    assert handle.status is GoalStatus.ABORTED
    assert handle.result is not None
    assert handle.result.error_code is ErrorCode.PATH_TOLERANCE_VIOLATED
    np.testing.assert_allclose(held.positions, disturbed)
    np.testing.assert_allclose(ctrl.update(1.0, disturbed).positions, disturbed)


def test_unlimited_path_tolerance_ignores_errors() -> None:
    ctrl = JointTrajectoryController(JOINTS, ControllerConfig(path_position_tolerance=0.01))
    handle = ctrl.submit(goal(point(2.0, 1, 1), path_tolerance=(
        JointTolerance('a', position=-1.0), JointTolerance('b', position=-1.0))),
        0.0, [0.0, 0.0])
    run(ctrl, 0.0, 1.0, offset=0.2)
    assert handle.status is GoalStatus.ACTIVE


def test_zero_tolerance_means_the_controller_default() -> None:
    ctrl = JointTrajectoryController(JOINTS, ControllerConfig(path_position_tolerance=0.01))
    handle = ctrl.submit(goal(point(2.0, 1, 1), path_tolerance=(JointTolerance('a'),)),
                         0.0, [0.0, 0.0])
    run(ctrl, 0.0, 0.5)
    ctrl.update(0.5, [0.05, 0.0])
    assert handle.result is not None
    assert handle.result.error_code is ErrorCode.PATH_TOLERANCE_VIOLATED


def test_goal_time_tolerance_exceeded_aborts(ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(1.0, 1, 1), goal_time_tolerance_s=0.2,
                              goal_tolerance=(JointTolerance('a', position=0.01),)),
                         0.0, [0.0, 0.0])
    # The joint lags 0.1 behind (a stuck axis): it never reaches the goal tolerance.
    run(ctrl, 0.0, 1.1, offset=-0.1)
    assert handle.status is GoalStatus.ACTIVE  # still within the goal time tolerance
    run(ctrl, 1.1, 1.3, offset=-0.1, q=np.array([0.9, 1.0]))
    assert handle.status is GoalStatus.ABORTED
    assert handle.result is not None
    assert handle.result.error_code is ErrorCode.GOAL_TOLERANCE_VIOLATED


def test_unlimited_goal_time_waits(ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(1.0, 1, 1), goal_time_tolerance_s=-1.0),
                         0.0, [0.0, 0.0])
    run(ctrl, 0.0, 5.0, offset=-0.1)
    assert handle.status is GoalStatus.ACTIVE


def test_cancel_holds_position(ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(2.0, 1, 1)), 0.0, [0.0, 0.0])
    t, command = run(ctrl, 0.0, 1.0)
    assert ctrl.cancel(handle, command)
    assert handle.status is GoalStatus.CANCELED
    _, later = run(ctrl, t, t + 1.0, q=command)
    np.testing.assert_allclose(later, command)
    assert not ctrl.cancel(handle, command)


def test_future_start_time_holds_until_start(ctrl: JointTrajectoryController) -> None:
    ctrl.submit(goal(point(1.0, 1, 1), start_time_s=2.0), 0.0, [0.0, 0.0])
    _, command = run(ctrl, 0.0, 1.9)
    np.testing.assert_allclose(command, [0.0, 0.0])
    _, command = run(ctrl, 1.9, 3.1, q=command)
    np.testing.assert_allclose(command, [1.0, 1.0])


def test_config_rejects_tolerance_between_minus_one_and_zero() -> None:
    with pytest.raises(ValueError, match='goal_position_tolerance'):
        ControllerConfig(goal_position_tolerance=-0.5)
