"""Every plan is checked against the robot's joint limits before anything moves.

The cases are the ones an outside probe found the executor and the sim accepting on the UR5e:
a plan to 100 rad on the pan joint, an elbow target of 4.0 rad (limit ±π), 3 rad in 1 ms, and
point velocities of 1e6 rad/s.
"""

from __future__ import annotations

import math

import pytest

from raapwaste_executor.config import ExecutorConfig
from raapwaste_executor.machine import PlanExecution
from raapwaste_executor.records import JointStateSample, Outcome
from raapwaste_executor.validation import check_plan
from raapwaste_robots import load_robot
from raapwaste_robots.limits import RobotLimits, plan_limit_violation
from raapwaste_robots.plans import Plan, Segment, Trajectory, TrajectoryPoint

UR5E = load_robot('ur5e', 'vacuum')
LIMITS = RobotLimits.of(UR5E)
HOME = tuple(float(q) for q in UR5E.home)
NAMES = tuple(UR5E.joint_names)


def moved(joint: int, to: float) -> tuple[float, ...]:
    return tuple(to if i == joint else q for i, q in enumerate(HOME))


def plan(*points: TrajectoryPoint, names: tuple[str, ...] = NAMES,
         start_time_s: float = 10.0) -> Plan:
    return Plan(1, start_time_s, (Segment('approach', 0.0, Trajectory(names, points)),))


def zero() -> tuple[float, ...]:
    return tuple(0.0 for _ in HOME)


FINDINGS = {
    'pan to 100 rad': (plan(TrajectoryPoint(0.0, HOME, zero()),
                            TrajectoryPoint(60.0, moved(0, 100.0), zero())),
                       'shoulder_pan_joint position'),
    'elbow to 4.0 rad': (plan(TrajectoryPoint(0.0, HOME, zero()),
                              TrajectoryPoint(5.0, moved(2, 4.0), zero())),
                         'elbow_joint position'),
    '3 rad in 1 ms': (plan(TrajectoryPoint(0.0, HOME, zero()),
                           TrajectoryPoint(0.001, moved(0, HOME[0] + 3.0), zero())),
                      'shoulder_pan_joint mean velocity'),
    '1e6 rad/s': (plan(TrajectoryPoint(0.0, HOME, zero()),
                       TrajectoryPoint(1.0, HOME, tuple(1e6 for _ in HOME))),
                  'shoulder_pan_joint velocity'),
}


@pytest.mark.parametrize('finding', sorted(FINDINGS))
def test_the_probes_findings_are_refused_naming_joint_value_and_limit(finding: str) -> None:
    bad, words = FINDINGS[finding]
    why = plan_limit_violation(bad, NAMES, UR5E.limits)
    assert why is not None and words in why, why
    assert 'beyond its limit' in why and 'segment 0' in why
    state = JointStateSample(NAMES, HOME, zero(), 0.0)
    refusal = check_plan(bad, 0.0, state, 0.01, LIMITS)
    assert refusal is not None and refusal[0] is Outcome.INVALID_PLAN, refusal
    execution = PlanExecution(bad, ExecutorConfig(), limits=LIMITS)
    execution.begin(0.0, state)
    assert execution.outcome is Outcome.INVALID_PLAN and words in execution.message


def test_a_plan_within_the_limits_passes_in_any_joint_order() -> None:
    target = moved(0, HOME[0] + 1.0)
    good = plan(TrajectoryPoint(0.0, HOME, zero()), TrajectoryPoint(2.0, target, zero()))
    assert plan_limit_violation(good, NAMES, UR5E.limits) is None
    order = (5, 4, 3, 2, 1, 0)
    shuffled = plan(TrajectoryPoint(0.0, tuple(HOME[i] for i in order), zero()),
                    TrajectoryPoint(2.0, tuple(target[i] for i in order), zero()),
                    names=tuple(NAMES[i] for i in order))
    assert plan_limit_violation(shuffled, NAMES, UR5E.limits) is None


def test_accelerations_and_joints_of_another_robot_are_refused() -> None:
    fast = plan(TrajectoryPoint(0.0, HOME, zero(), tuple(50.0 for _ in HOME)))
    why = plan_limit_violation(fast, NAMES, UR5E.limits)
    assert why is not None and 'acceleration 50.0000' in why
    other = plan(TrajectoryPoint(0.0, (0.0, 0.0, 0.0, 0.0)), names=('a', 'b', 'c', 'd'))
    why = plan_limit_violation(other, NAMES, UR5E.limits)
    assert why is not None and "are not the robot's" in why


def test_a_jump_between_segments_is_refused() -> None:
    first = Segment('approach', 0.0, Trajectory(NAMES, (
        TrajectoryPoint(0.0, HOME, zero()), TrajectoryPoint(1.0, HOME, zero()))))
    second = Segment('retreat', 1.0, Trajectory(NAMES, (
        TrajectoryPoint(0.0, moved(1, HOME[1] + 0.5), zero()),
        TrajectoryPoint(1.0, moved(1, HOME[1] + 0.5), zero()))))
    why = plan_limit_violation(Plan(1, 0.0, (first, second)), NAMES, UR5E.limits)
    assert why is not None and 'jumps' in why and 'shoulder_lift_joint' in why
    assert math.isfinite(float(why.split('jumps ')[1].split()[0]))


def two_segments(gap_s: float, step_rad_s: float) -> Plan:
    """A motion in two segments, the second starting ``gap_s`` after the first ends (as the
    stamps come out of DDS: a nanosecond either way, or a round-off), its first velocity
    ``step_rad_s`` off the first's last."""
    v = tuple(0.2 if i == 0 else 0.0 for i in range(len(HOME)))
    stepped = tuple(x + step_rad_s if i == 0 else x for i, x in enumerate(v))
    mid = moved(0, HOME[0] + 0.1)
    first = Trajectory(NAMES, (TrajectoryPoint(0.0, HOME, zero()),
                               TrajectoryPoint(1.0, mid, v)))
    second = Trajectory(NAMES, (TrajectoryPoint(0.0, mid, stepped),
                                TrajectoryPoint(1.0, moved(0, HOME[0] + 0.3), zero())))
    return Plan(1, 10.0, (Segment('retreat', 0.0, first),
                          Segment('pre_place', 1.0 + gap_s, second)))


@pytest.mark.parametrize('gap_s', [0.0, 2.2e-16, 1e-9, -1e-9])
def test_segments_meet_at_one_instant_however_the_stamps_rounded(gap_s: float) -> None:
    """The same plan is judged the same whether its boundary times are equal, a round-off or a
    nanosecond apart: a velocity step at the boundary is refused as a jump, never as an
    'acceleration' of 1e14 rad/s² (the graph refused 11 % of the delta's plans so, headless
    none)."""
    assert plan_limit_violation(two_segments(gap_s, 0.0), NAMES, UR5E.limits) is None
    why = plan_limit_violation(two_segments(gap_s, 0.08), NAMES, UR5E.limits)
    assert why is not None and 'velocity jumps 0.0800' in why, why
    assert "segment 1 ('pre_place') point 0" in why
