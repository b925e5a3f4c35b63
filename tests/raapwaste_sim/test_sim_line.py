"""A line of two robots in one world: each driven by its own controller, its gripper's events
carrying its place, the pieces it places counted as its own."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from sim_testing import CELL, make_mount
from test_sim_pick_place import pick_goal, spawn_settled

from raapwaste_robots.line import line_cell, line_material_bins, station_bin
from raapwaste_robots.materials import Material
from raapwaste_sim.config import SimConfig, SpawnConfig
from raapwaste_sim.controller import GoalStatus, TrajectoryGoal
from raapwaste_sim.events import EventKind
from raapwaste_sim.gripper import GripperCommand
from raapwaste_sim.metrics import MetricsAccumulator
from raapwaste_sim.mount import at_offset
from raapwaste_sim.trajectory import TrajectoryPoint
from raapwaste_sim.world import SimWorld

OFFSET_M = 1.5


@pytest.fixture
def line(gantry_urdf: Path) -> Iterator[SimWorld]:
    mount = make_mount(gantry_urdf)
    world = SimWorld(SimConfig(spawn=SpawnConfig(rate_per_min=0.0)),
                     [mount, at_offset(mount, OFFSET_M)], line_cell([CELL, CELL], [0.0, OFFSET_M]),
                     np.random.default_rng(3))
    world.setup()
    yield world
    world.close()


def moved(goal: TrajectoryGoal, dx_m: float) -> TrajectoryGoal:
    """``goal`` for the gantry ``dx_m`` downstream: its x joint counts from its own base."""
    return TrajectoryGoal(joint_names=goal.joint_names, points=tuple(
        TrajectoryPoint((p.positions[0] - dx_m, *p.positions[1:]), p.time_from_start_s,
                        velocities=p.velocities) for p in goal.points))


def test_each_robot_moves_on_its_own_controller(line: SimWorld) -> None:
    first, second = line.stations
    home = line.joint_state(0).positions
    target = (home[0] + 0.2, home[1], home[2])
    goal = TrajectoryGoal(joint_names=('x', 'y', 'z'), points=(
        TrajectoryPoint(target, 1.0, velocities=(0.0, 0.0, 0.0)),))
    handle = second.controller.submit(goal, line.t_s, line.joint_state(1).positions)
    line.run_until(line.t_s + 1.5)
    assert handle.status is GoalStatus.SUCCEEDED
    assert line.joint_state(1).positions == pytest.approx(target, abs=1e-3)
    assert line.joint_state(0).positions == pytest.approx(home, abs=1e-6)
    # The same joints, its own base: the second TCP is the first's moved along the belt.
    dx = line.tcp_pose(1)[:3, 3] - line.tcp_pose(0)[:3, 3]
    assert dx == pytest.approx((OFFSET_M + 0.2, 0.0, 0.0), abs=1e-3)
    assert line.station_view(1).joint_state() == line.joint_state(1)


def test_the_second_robot_places_into_its_own_bin_and_the_metrics_know_it(
        line: SimWorld) -> None:
    oid = spawn_settled(line, Material.STONE, OFFSET_M - 0.8)
    bin_xy = tuple(CELL.bins['stone'][:2, 3])
    # Planned in the second robot's station frame: the piece and its bin OFFSET_M upstream.
    goal = pick_goal(line, oid, (bin_xy[0] + OFFSET_M, bin_xy[1]))
    station = line.stations[1]
    station.controller.submit(moved(goal, OFFSET_M), line.t_s, line.joint_state(1).positions)
    station.gripper.command(GripperCommand.vacuum(-60_000.0))
    line.run_until(line.t_s + 4.0)
    station.gripper.command(GripperCommand.vacuum(0.0))
    line.run_until(line.t_s + 2.0)
    events = [e for e in line.events if e.object_id == oid]
    assert [(e.kind, e.robot) for e in events if e.kind in (
        EventKind.GRASPED, EventKind.RELEASED)] == [(EventKind.GRASPED, 1),
                                                    (EventKind.RELEASED, 1)]
    placed = [e for e in events if e.kind is EventKind.PLACED]
    assert [e.bin_name for e in placed] == [station_bin('stone', 1)] == ['stone@2']
    assert line.stations[0].gripper.held_object_id == -1
    bins = {Material(m): names for m, names in line_material_bins([CELL, CELL]).items()}
    metrics = MetricsAccumulator(bins)
    metrics.add_events(line.events)
    assert metrics.report(60.0).totals.placed_correct == 1
    per_robot = metrics.per_robot(['robot1', 'robot2'], 60.0)
    assert per_robot['robot2']['placed_correct'] == 1 and per_robot['robot1']['grasped'] == 0
    assert metrics.picked_twice == 0
    assert not line.cell_contacts


def test_the_sim_node_settings_give_each_robot_of_a_line_its_own() -> None:
    from raapwaste_sim.errors import SimConfigError
    from raapwaste_sim.settings import line_settings, station_offsets

    stations = line_settings({'robot': 'delta,ur5e', 'cell': 'delta,ur5e',
                              'line.station_spacing_m': 2.5})
    assert [(s.robot, s.cell, s.gripper) for s in stations] == [
        ('delta', 'delta', 'vacuum'), ('ur5e', 'ur5e', 'vacuum')]
    assert station_offsets(stations) == [0.0, 2.5]
    assert [s.robot for s in line_settings({'robot': 'delta'})] == ['delta']
    with pytest.raises(SimConfigError, match='motion_profile'):
        line_settings({'robot': 'delta,ur5e', 'motion_profile': 'default,default,default'})


def test_an_event_keeps_its_robot_across_the_message() -> None:
    from raapwaste_sim import conversions as conv
    from raapwaste_sim.events import SimEvent

    event = SimEvent(3.0, EventKind.GRASPED, 7, Material.WOOD, (0.1, 0.0, 0.05), robot=1)
    assert conv.sim_event_from_msg(conv.sim_event_msg(event)).robot == 1
