"""Plan messages to tickets, and the way home, without a ROS graph."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_bt.conversions import (
    announcement_from_msg,
    announcement_msg,
    plan_request,
    single_segment_plan,
    ticket_from_plan,
)
from raapwaste_bt.errors import HomeMotionError
from raapwaste_bt.home import home_trajectory
from raapwaste_executor.conversions import plan_from_msg
from raapwaste_executor.records import JointStateSample
from raapwaste_executor.validation import validate_plan
from raapwaste_line.claims import Announcement, Claim
from raapwaste_robots.loader import load_robot
from raapwaste_robots.model import RobotModel
from raapwaste_scheduler.conversions import exclusions, pick_deadlines, releases


@pytest.fixture(scope='module')
def ur5e() -> RobotModel:
    return load_robot('ur5e', 'vacuum')


def test_the_way_home_starts_at_the_state_and_ends_at_home(ur5e: RobotModel) -> None:
    names = tuple(ur5e.joint_names)
    start = JointStateSample(names, tuple(float(q) + 0.3 for q in ur5e.home))
    trajectory = home_trajectory(start, names, ur5e.home, ur5e.limits)
    assert trajectory.points[0].positions == pytest.approx(start.positions)
    assert np.allclose(trajectory.points[-1].positions, ur5e.home, atol=1e-6)
    assert trajectory.points[-1].velocities == pytest.approx([0.0] * len(names), abs=1e-6)


def test_the_way_home_needs_every_joint(ur5e: RobotModel) -> None:
    with pytest.raises(HomeMotionError, match='lacks'):
        home_trajectory(JointStateSample(('x',), (0.0,)), tuple(ur5e.joint_names), ur5e.home,
                        ur5e.limits)


def test_a_home_plan_is_a_valid_plan_whose_ticket_ends_at_home(ur5e: RobotModel) -> None:
    names = tuple(ur5e.joint_names)
    start = JointStateSample(names, tuple(float(q) - 0.2 for q in ur5e.home))
    trajectory = home_trajectory(start, names, ur5e.home, ur5e.limits)
    msg = single_segment_plan('home', trajectory, start_time_s=12.5)
    validate_plan(plan_from_msg(msg))
    ticket = ticket_from_plan(msg)
    assert ticket.start_time_s == pytest.approx(12.5)
    assert ticket.end_time_s == pytest.approx(12.5 + trajectory.duration_s, abs=1e-6)
    assert np.allclose(ticket.end_state.positions, ur5e.home, atol=1e-6)
    assert ticket.payload is msg


def test_a_claim_announcement_survives_its_message() -> None:
    announcement = Announcement(2, 12.5, 7, (Claim(2, 41, 14.25, 12.0), Claim(2, 43, 15.5, 12.4)),
                                ((1, 19), (3, 4)))
    assert announcement_from_msg(announcement_msg(announcement)) == announcement


def test_a_malformed_announcement_is_named_not_raised() -> None:
    msg = announcement_msg(Announcement(1, 3.0, 2, (), ((2, 5),)))
    msg.heard_sequences = []
    reason = announcement_from_msg(msg)
    assert isinstance(reason, str) and '1 heard robots but 0 sequences' in reason


def test_a_plan_request_reads_back_as_the_scheduler_reads_it() -> None:
    start = JointStateSample(('j1', 'j2'), (0.1, 0.2), (0.5, 0.0))
    msg = plan_request(start, 12.5, (3, 4), ((7, 13.25),), (5, 9))
    assert msg.start_state.velocity.tolist() == [0.5, 0.0]
    assert exclusions(msg.exclude_object_ids_csv) == (3, 4)
    assert pick_deadlines(msg) == {7: pytest.approx(13.25)}
    assert releases(msg) == (5, 9)
