"""Timed gripper commands on the sim clock (raapwaste_sim.gripper_schedule), without ROS."""

from __future__ import annotations

import math

import pytest

from raapwaste_sim.config import GripperSimConfig
from raapwaste_sim.gripper import GripperCommand, GripperCommandError, SimGripper
from raapwaste_sim.gripper_schedule import GripperSchedule
from tests.raapwaste_sim.sim_testing import vacuum_model

ON = GripperCommand.vacuum(-60_000.0)
OFF = GripperCommand.vacuum(0.0)


def cup() -> SimGripper:
    return SimGripper(vacuum_model(), GripperSimConfig())


def suction(gripper: SimGripper) -> bool:
    return gripper.state().pressure_pa < 0.0


def test_a_command_for_later_waits_until_its_time() -> None:
    gripper, schedule = cup(), GripperSchedule()
    taken = schedule.submit(gripper, ON, 1.0, now_s=0.5)
    assert taken.queued and 'queued for t = 1.0000 s' in taken.message
    assert not suction(gripper) and schedule.next_s == 1.0
    assert schedule.apply_due(gripper, 1.0 - 1e-6) == 0 and not suction(gripper)
    assert schedule.apply_due(gripper, 1.0) == 1 and suction(gripper)
    assert len(schedule) == 0 and schedule.applied_on_time == 1


def test_a_command_at_once_or_for_a_passed_time_applies_now() -> None:
    gripper, schedule = cup(), GripperSchedule()
    taken = schedule.submit(gripper, ON, 0.0, now_s=3.0)
    assert not taken.queued and taken.message == '' and suction(gripper)
    taken = schedule.submit(gripper, OFF, 2.5, now_s=3.0)
    assert not taken.queued and 'had passed' in taken.message and not suction(gripper)


def test_queued_commands_apply_in_time_order_and_none_replaces_another() -> None:
    gripper, schedule = cup(), GripperSchedule()
    schedule.submit(gripper, OFF, 2.0, now_s=0.0)
    schedule.submit(gripper, ON, 1.0, now_s=0.0)  # earlier, sent later: both stay
    assert len(schedule) == 2
    schedule.apply_due(gripper, 1.5)
    assert suction(gripper)
    schedule.apply_due(gripper, 2.0)
    assert not suction(gripper)
    # The same time: arrival order (the last one wins the setpoint).
    schedule.submit(gripper, OFF, 3.0, now_s=2.0)
    schedule.submit(gripper, ON, 3.0, now_s=2.0)
    assert schedule.apply_due(gripper, 3.0) == 2 and suction(gripper)


def test_clear_drops_the_queue_before_the_command() -> None:
    gripper, schedule = cup(), GripperSchedule()
    schedule.submit(gripper, ON, 1.0, now_s=0.0)
    schedule.submit(gripper, OFF, 2.0, now_s=0.0)
    taken = schedule.submit(gripper, None, 0.0, now_s=0.5, clear=True)
    assert not taken.queued and '2 queued command(s) dropped' in taken.message
    assert schedule.apply_due(gripper, 5.0) == 0 and not suction(gripper)
    assert schedule.dropped == 2


@pytest.mark.parametrize('command, execute_at_s, words', [
    (GripperCommand.vacuum(math.nan), 1.0, 'pressure_pa'),
    (GripperCommand.finger(0.01), 1.0, 'pressure_pa'),
    (ON, math.inf, 'execute_at'),
    (ON, -1.0, 'execute_at'),
])
def test_a_bad_command_is_refused_on_arrival_not_queued(
        command: GripperCommand, execute_at_s: float, words: str) -> None:
    gripper, schedule = cup(), GripperSchedule()
    with pytest.raises(GripperCommandError, match=words):
        schedule.submit(gripper, command, execute_at_s, now_s=0.0)
    assert len(schedule) == 0 and not suction(gripper)
