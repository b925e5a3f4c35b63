"""A plan may start from the moving state the running plan hands over: its first point must
match the state predicted at its start time in position and in velocity (MoveIt's start
tolerance, with the velocity a moving start needs); any other first point is refused with
START_STATE_MISMATCH naming what differs."""

from __future__ import annotations

import pytest

from raapwaste_executor.config import ExecutorConfig
from raapwaste_executor.machine import PlanExecution
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_executor.validation import check_plan
from raapwaste_robots import load_robot
from raapwaste_robots.limits import RobotLimits
from raapwaste_robots.plans import Plan, Segment, Trajectory, TrajectoryPoint

UR5E = load_robot('ur5e', 'vacuum')
LIMITS = RobotLimits.of(UR5E)
NAMES = tuple(UR5E.joint_names)
HOME = tuple(float(q) for q in UR5E.home)
SPEED = (0.5, -0.2, 0.1, 0.0, 0.0, 0.3)  # rad/s, the arm on its way at the hand-over


def _ramp(start_s: float, q0: tuple[float, ...], qd0: tuple[float, ...], name: str) -> Plan:
    """A plan that starts at ``(q0, qd0)`` and brakes to rest at 1 rad/s^2 per unit speed."""
    stop_s = 1.0
    q1 = tuple(q + v * stop_s / 2 for q, v in zip(q0, qd0))
    rest = tuple(0.0 for _ in q0)
    points = (TrajectoryPoint(0.0, q0, qd0), TrajectoryPoint(stop_s, q1, rest))
    return Plan(1, start_s, (Segment(name, 0.0, Trajectory(NAMES, points)),))


def _running_plan_ending_in_motion() -> PlanExecution:
    """A plan whose last point moves at SPEED (a blended transfer handed over mid-way)."""
    rest = tuple(0.0 for _ in HOME)
    end = tuple(q + v / 2 for q, v in zip(HOME, SPEED))
    points = (TrajectoryPoint(0.0, HOME, rest), TrajectoryPoint(1.0, end, SPEED))
    return PlanExecution(Plan(0, 1.0, (Segment('transfer', 0.0, Trajectory(NAMES, points)),)),
                         ExecutorConfig(), limits=LIMITS)


def test_the_running_plans_end_state_is_predicted_in_motion() -> None:
    before = _running_plan_ending_in_motion()
    state = before.final_state()
    assert state.velocities == SPEED
    assert state.stamp_s == pytest.approx(2.0)


def test_a_first_point_matching_the_moving_hand_over_is_accepted() -> None:
    handed = _running_plan_ending_in_motion().final_state()
    nxt = _ramp(handed.stamp_s, handed.positions, SPEED, 'approach')
    assert check_plan(nxt, 1.5, handed, 0.01, LIMITS, 0.1) is None
    execution = PlanExecution(nxt, ExecutorConfig(), limits=LIMITS)
    execution.begin(1.5, handed, after_predecessor=True)
    assert execution.outcome is None, execution.message


@pytest.mark.parametrize('case, words', [
    ('from rest', "first point's velocity is 0.5000 rad/s"),
    ('too fast', "first point's velocity is 0.2000 rad/s"),
    ('later', 'a moving hand-over must start when the state is predicted'),
    ('elsewhere', 'first point is 0.0500 rad from the joint state'),
])
def test_any_other_first_point_is_refused_saying_what_differs(case: str, words: str) -> None:
    handed = _running_plan_ending_in_motion().final_state()
    q0, qd0, start_s = handed.positions, SPEED, handed.stamp_s
    if case == 'from rest':
        qd0 = tuple(0.0 for _ in SPEED)
    elif case == 'too fast':
        qd0 = tuple(v + 0.2 if i == 1 else v for i, v in enumerate(SPEED))
    elif case == 'later':
        start_s += 0.15  # the arm would have been held (or braked) meanwhile
    else:
        q0 = tuple(q + 0.05 if i == 0 else q for i, q in enumerate(q0))
    nxt = _ramp(start_s, q0, qd0, 'approach')
    execution = PlanExecution(nxt, ExecutorConfig(), limits=LIMITS)
    execution.begin(1.5, handed, after_predecessor=True)
    assert execution.outcome is Outcome.START_STATE_MISMATCH
    assert words in execution.message, execution.message


def test_a_plan_starting_at_rest_from_an_arm_at_rest_is_checked_as_before() -> None:
    state = JointStateSample(NAMES, HOME, tuple(0.0 for _ in HOME), 0.0)
    rest = tuple(0.0 for _ in HOME)
    still = Plan(1, 1.0, (Segment('approach', 0.0, Trajectory(NAMES, (
        TrajectoryPoint(0.0, HOME, rest), TrajectoryPoint(1.0, HOME, rest)))),))
    assert check_plan(still, 0.0, state, 0.01, LIMITS, 0.1) is None
