"""The trajectory controller mirrors joint_trajectory_controller: each rejection and abort."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_sim.controller import (
    ControllerConfig,
    ErrorCode,
    GoalStatus,
    JointTolerance,
    JointTrajectoryController,
    TrajectoryGoal,
)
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
    """Kinematic loop: measured = the previous command moved on by its velocity for a step
    (+ offset); returns (t, last command)."""
    t = t0
    command = np.zeros(2) if q is None else q
    velocity = np.zeros(2)
    while t < t1 - 1e-12:
        state = ctrl.update(t, command + velocity * DT * (t > t0) + offset, velocity)
        command, velocity = state.positions, state.velocities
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
    # Smooth: the new trajectory starts from the last command at its time (JTC's state before
    # the trajectory, one step back), not at a jump: linear to the point at t + 1 s.
    next_command = ctrl.update(t, command).positions
    np.testing.assert_allclose(next_command, command + (-1.0 - command) * DT / (1.0 + DT),
                               atol=1e-9)
    run(ctrl, t, t + 1.2, q=command)
    assert second.status is GoalStatus.SUCCEEDED


def test_path_tolerance_violation_aborts_and_holds(ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(2.0, 1, 1),
                              path_tolerance=(JointTolerance('a', position=0.05),)),
                         0.0, [0.0, 0.0])
    run(ctrl, 0.0, 0.5)
    disturbed = np.array([0.4, 0.0])  # desired about 0.25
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
    handle = ctrl.submit(goal(point(1.0, 1, 1), goal_time_tolerance_s=-1.0,
                              goal_tolerance=(JointTolerance('a', position=0.01),)),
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


@pytest.mark.parametrize(('first', 'expected_at_1s'), [
    (point(1.0, 1, 1), 1.0 / 3.0),  # positions only: linear
    (point(1.0, 1, 1, 0.0, 0.0), 3.0 / 9.0 - 2.0 / 27.0),  # with velocities: cubic
    (TrajectoryPoint((1.0, 1.0), 1.0, (0.0, 0.0), (0.0, 0.0)),  # and accelerations: quintic
     10.0 / 27.0 - 15.0 / 81.0 + 6.0 / 243.0),
])
def test_before_the_first_point_a_spline_runs_from_the_state_at_acceptance(
        ctrl: JointTrajectoryController, first: TrajectoryPoint, expected_at_1s: float) -> None:
    # JTC's Trajectory::sample: accepted at 0 s, start time 2 s, first point 1 s after it: from
    # the state at acceptance (at rest at 0) to the first point at 3 s, of the order the first
    # point allows (s = 1/3 of the way at 1 s).
    ctrl.submit(goal(first, start_time_s=2.0), 0.0, [0.0, 0.0])
    t, command = run(ctrl, 0.0, 1.0)
    np.testing.assert_allclose(ctrl.update(t, command).positions, expected_at_1s, atol=1e-9)
    _, command = run(ctrl, t, 3.1, q=command)
    np.testing.assert_allclose(command, [1.0, 1.0])


def test_stamp_zero_starts_at_acceptance(ctrl: JointTrajectoryController) -> None:
    ctrl.update(5.0, [0.0, 0.0])
    ctrl.submit(goal(point(1.0, 1, 1)), 5.0, [0.0, 0.0])
    np.testing.assert_allclose(ctrl.update(5.5, [0.0, 0.0]).positions, [0.5, 0.5], atol=1e-9)


def test_a_goal_accepted_after_its_first_point_starts_where_its_trajectory_is(
        ctrl: JointTrajectoryController) -> None:
    ctrl.update(2.5, [0.0, 0.0])
    ctrl.submit(goal(point(0.0, 0, 0), point(1.0, 1, 1), start_time_s=2.0), 2.5, [0.0, 0.0])
    np.testing.assert_allclose(ctrl.update(2.5, [0.0, 0.0]).positions, [0.5, 0.5], atol=1e-9)


def test_config_rejects_a_negative_tolerance() -> None:
    with pytest.raises(ValueError, match='goal_position_tolerance'):
        ControllerConfig(goal_position_tolerance=-0.5)


# -- ported from joint_trajectory_controller's own action tests (test_trajectory_actions.cpp) --

def test_jazzy_defaults() -> None:
    cfg = ControllerConfig()
    assert (cfg.path_position_tolerance, cfg.goal_position_tolerance, cfg.goal_time_tolerance_s,
            cfg.stopped_velocity_tolerance) == (0.0, 0.0, 0.0, 0.01)
    assert not cfg.allow_nonzero_velocity_at_trajectory_end and not cfg.splice_at_start_time


@pytest.mark.parametrize(('bad_goal', 'text'), [
    (TrajectoryGoal(('a',), (TrajectoryPoint((0.0,), 1.0),)), "don't match the controller"),
    (TrajectoryGoal((), (TrajectoryPoint((), 1.0),)), "don't match the controller"),
    (goal(), 'Empty trajectory received.'),
    (TrajectoryGoal(('a', 'c'), (TrajectoryPoint((0.0, 0.0), 1.0),)),
     "Incoming joint c doesn't match the controller's joints."),
    (goal(point(1.0, 0, 0), point(1.0, 1, 1)), 'not strictly increasing'),
    (goal(point(1.0, 0, 0, 0.1, 0.0)), 'Velocity of last trajectory point of joint a is not'),
    (goal(point(1.0, 1, 1), start_time_s=5.0), 'that ends in the past'),
])
def test_goals_jtc_rejects_at_goal_response_with_its_reason(
        ctrl: JointTrajectoryController, bad_goal: TrajectoryGoal, text: str) -> None:
    handle = ctrl.submit(bad_goal, 10.0, [0.0, 0.0])
    assert handle.status is GoalStatus.REJECTED
    assert handle.result is not None and text in handle.result.error_string


@pytest.mark.parametrize('tolerance', [JointTolerance('c', position=0.1),
                                       JointTolerance('a', position=-2.0),
                                       JointTolerance('a', velocity=-0.5)])
def test_illegal_tolerances_fall_back_to_the_defaults_with_a_warning(
        tolerance: JointTolerance) -> None:
    ctrl = JointTrajectoryController(JOINTS, ControllerConfig(path_position_tolerance=0.05))
    handle = ctrl.submit(goal(point(2.0, 1, 1), path_tolerance=(
        JointTolerance('b', position=-1.0), tolerance)), 0.0, [0.0, 0.0])
    assert handle.status is GoalStatus.ACTIVE
    assert handle.warnings and 'default tolerances' in handle.warnings[0]
    run(ctrl, 0.0, 0.5)
    ctrl.update(0.5, [0.0, 0.3])  # joint b: its -1 was dropped with the rest; 0.05 holds
    assert handle.result is not None
    assert handle.result.error_code is ErrorCode.PATH_TOLERANCE_VIOLATED


def test_feedback_is_desired_actual_and_their_difference(
        ctrl: JointTrajectoryController) -> None:
    handle = ctrl.submit(goal(point(1.0, 1, 1)), 0.0, [0.0, 0.0])
    ctrl.update(0.0, [0.0, 0.0])
    ctrl.update(0.5, [0.4, 0.45], [0.9, 1.1])
    fb = handle.feedback
    assert fb is not None
    np.testing.assert_allclose(fb.error.positions, fb.desired.positions - fb.actual.positions)
    np.testing.assert_allclose(fb.error.velocities,
                               fb.desired.velocities - fb.actual.velocities)
    np.testing.assert_allclose(fb.actual.velocities, [0.9, 1.1])
    assert fb.error.positions[0] > 0.0  # desired 0.5, actual 0.4: desired - actual


def test_success_and_abort_texts_are_jtcs(ctrl: JointTrajectoryController) -> None:
    done = ctrl.submit(goal(point(0.5, 0.1, 0.1)), 0.0, [0.0, 0.0])
    run(ctrl, 0.0, 0.6)
    assert done.result is not None and done.result.error_string == 'Goal successfully reached!'
    strict = JointTrajectoryController(JOINTS, ControllerConfig(path_position_tolerance=0.01))
    handle = strict.submit(goal(point(1.0, 1, 1)), 0.0, [0.0, 0.0])
    run(strict, 0.0, 0.2)
    strict.update(0.2, [0.5, 0.0])
    assert handle.result is not None
    assert handle.result.error_string.startswith('Aborted due to path tolerance violation')


# -- segments sent ahead of their stamps (the executor's chained segments) ----------------------

def planned(t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth planned motion of both joints: positions, velocities, accelerations at t."""
    t = np.asarray(t, dtype=np.float64)
    w = 3.0 * np.pi
    q = np.stack([0.5 * np.sin(w * t) + 0.3 * t, 0.4 * np.cos(2.0 * t)], axis=-1)
    qd = np.stack([0.5 * w * np.cos(w * t) + 0.3, -0.8 * np.sin(2.0 * t)], axis=-1)
    qdd = np.stack([-0.5 * w * w * np.sin(w * t), -1.6 * np.cos(2.0 * t)], axis=-1)
    return q, qd, qdd


def planned_segment(t0: float, t1: float, plan_start_s: float) -> TrajectoryGoal:
    """The planned motion from t0 to t1 sampled every 20 ms (as the scheduler's segments),
    stamped with its absolute start; it ends moving."""
    times = np.linspace(t0, t1, int(round((t1 - t0) / 0.02)) + 1)
    q, qd, qdd = planned(times)
    return goal(*(TrajectoryPoint(tuple(q[i]), float(times[i] - t0), tuple(qd[i]), tuple(qdd[i]))
                  for i in range(len(times))), start_time_s=plan_start_s + t0)


BOUNDARIES_S = (0.0, 1.0, 1.5, 2.0)


def chained_run(splice: bool, lead_s: float) -> tuple[np.ndarray, np.ndarray, list[object]]:
    """Three chained segments (0-1, 1-1.5, 1.5-2 s of the plan starting at 10 s), each sent
    ``lead_s`` before its stamp: the times and commands of the steps from 10 to 12 s, and the
    handles."""
    ctrl = JointTrajectoryController(JOINTS, ControllerConfig(
        allow_nonzero_velocity_at_trajectory_end=True, splice_at_start_time=splice))
    segments = [planned_segment(t0, t1, 10.0)
                for t0, t1 in zip(BOUNDARIES_S[:-1], BOUNDARIES_S[1:])]
    command = planned(0.0)[0]
    handles, times, commands = [], [], []
    t = 10.0 - 1.0
    for k, segment in enumerate(segments):
        send_s = 10.0 + BOUNDARIES_S[k] - lead_s
        while t < send_s - 1e-12:
            command = ctrl.update(t, command).positions
            if t >= 10.0:
                times.append(t)
                commands.append(command)
            t += DT
        handles.append(ctrl.submit(segment, t, command))
    while t < 12.0 + 1.5 * DT:  # a step past the end (12 s): the last goal succeeds
        command = ctrl.update(t, command).positions
        times.append(t)
        commands.append(command)
        t += DT
    times_s = np.array(times)
    keep = times_s <= 12.0
    return times_s[keep], np.array(commands)[keep], handles


@pytest.mark.parametrize('lead_s', [0.3, 0.7])  # 0.7 s: before the previous one started
def test_chained_segments_sent_ahead_continue_the_motion_exactly(lead_s: float) -> None:
    times, commands, handles = chained_run(splice=True, lead_s=lead_s)
    deviation = np.max(np.abs(commands - planned(times - 10.0)[0]))
    assert deviation < 1e-6  # the planned motion, as if it were one trajectory
    # Goal semantics stay JTC's: a segment sent ahead preempts the running one at once.
    *superseded, last = handles
    for handle in superseded:
        assert handle.status is GoalStatus.ABORTED
        assert handle.result is not None and handle.result.error_code is ErrorCode.INVALID_GOAL
    assert last.status is GoalStatus.SUCCEEDED


def test_without_splicing_the_spline_from_the_state_at_acceptance_cuts_the_corner() -> None:
    # Jazzy's behaviour: the running trajectory is dropped at acceptance; one quintic from the
    # state there to the first point stands in for the 0.3 s of motion before the stamp.
    times, commands, _ = chained_run(splice=False, lead_s=0.3)
    window = (times > 10.7) & (times < 11.0)
    deviation = np.max(np.abs(commands[window] - planned(times[window] - 10.0)[0]))
    assert deviation > 1e-3
    on_time = (times >= 11.0) & (times < 11.2)  # on the second segment, before the third
    assert np.max(np.abs(commands[on_time] - planned(times[on_time] - 10.0)[0])) < 1e-6


def test_a_spliced_goal_takes_over_at_its_start_time_mid_trajectory() -> None:
    ctrl = JointTrajectoryController(JOINTS, ControllerConfig(splice_at_start_time=True))
    ctrl.submit(goal(point(2.0, 1, 1)), 0.0, [0.0, 0.0])  # 0 -> 1 rad in 2 s, linear
    t, command = run(ctrl, 0.0, 0.5)
    ctrl.submit(goal(point(1.0, 0, 0), start_time_s=1.0), t, command)  # back to 0 from 1 s
    command = ctrl.update(0.9, command).positions
    np.testing.assert_allclose(command, [0.45, 0.45], atol=1e-9)  # still the first trajectory
    # Then from its state at 1 s (0.5 rad) to the first point at 2 s.
    np.testing.assert_allclose(ctrl.update(1.5, command).positions, [0.25, 0.25], atol=1e-9)


def test_a_hold_is_never_delayed_by_splicing() -> None:
    ctrl = JointTrajectoryController(JOINTS, ControllerConfig(splice_at_start_time=True))
    ctrl.submit(goal(point(2.0, 1, 1)), 0.0, [0.0, 0.0])
    t, command = run(ctrl, 0.0, 1.0)
    ctrl.submit(goal(point(0.1, *command)), t, command)  # stamp 0: starts now
    _, later = run(ctrl, t, t + 0.5, q=command)
    np.testing.assert_allclose(later, command, atol=1e-3)
