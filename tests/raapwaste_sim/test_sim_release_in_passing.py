"""A piece let go by a moving tool flies on and falls: the sim decides where it lands.

The release point comes from the scheduler's ballistic model (``raapwaste_scheduler.
release``); the sim's physics, not that model, says whether the piece entered the bin.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from sim_testing import CELL, make_mount, vacuum_model
from test_sim_pick_place import joints_for_tcp, spawn_settled, surface_below

from raapwaste_robots.materials import Material
from raapwaste_scheduler.release import Opening, landing_offset_m, lands_inside
from raapwaste_sim.config import SimConfig, SpawnConfig
from raapwaste_sim.controller import TrajectoryGoal
from raapwaste_sim.events import EventKind
from raapwaste_sim.gripper import GripperCommand
from raapwaste_sim.trajectory import TrajectoryPoint
from raapwaste_sim.world import SimWorld

V = 0.35  # belt
SPEED_MPS = 0.8  # the tool's, along +y over the bin
CHUTE = dataclasses.replace(CELL, bin_sizes_m={'stone': np.array([0.3, 0.3, 0.4])},
                            bin_walls_m={'stone': 0.01}, bins={'stone': CELL.bins['stone']})
OPENING = Opening.of(CHUTE, 'stone')
RIM = OPENING.conveyor_T_rim[:3, 3]
PASS_Z_M = float(RIM[2]) + 0.35  # the TCP's height over the bin while it passes


def _carry_then_pass(world: SimWorld, oid: int) -> float:
    """Pick ``oid``, lift it, and pass over the chute at SPEED_MPS along +y without stopping;
    returns the time the pass starts (y = rim - 0.5 m)."""
    p = world.object_pose(oid)[:3, 3]
    z_touch = surface_below(world, p[0], p[1])

    def at(t: float, x: float, y: float, z: float,
           v: tuple[float, float, float] | None = None) -> TrajectoryPoint:
        return TrajectoryPoint(joints_for_tcp(world, x, y, z), t, velocities=v)

    belt = (V, 0.0, 0.0)
    x0, y0 = p[0], p[1]
    start_y = float(RIM[1]) - 0.5
    points = (at(1.0, x0 + V, y0, z_touch + 0.06, belt),
              at(1.5, x0 + 1.5 * V, y0, z_touch - 0.001, belt),
              at(1.8, x0 + 1.8 * V, y0, z_touch - 0.001, belt),
              at(2.3, x0 + 2.3 * V, y0, z_touch + 0.15, belt),
              at(3.8, float(RIM[0]), start_y, PASS_Z_M, (0.0, SPEED_MPS, 0.0)),
              at(3.8 + 1.0 / SPEED_MPS, float(RIM[0]), start_y + 1.0, PASS_Z_M,
                 (0.0, SPEED_MPS, 0.0)),
              at(4.6 + 1.0 / SPEED_MPS, float(RIM[0]), start_y + 1.2, PASS_Z_M, (0.0, 0.0, 0.0)))
    t0 = world.t_s
    world.controller.submit(TrajectoryGoal(joint_names=('x', 'y', 'z'), points=points), t0,
                            world.joint_state().positions)
    world.gripper.command(GripperCommand.vacuum(-60_000.0))
    world.run_until(t0 + 3.8)
    assert world.gripper.held_object_id == oid
    return t0 + 3.8


def _hang_m(world: SimWorld, oid: int) -> float:
    """How far the held piece's lowest point is below the TCP."""
    T = world.object_pose(oid)
    lowest = float(np.min(world.object_spec(oid).shape.vertices_m @ T[:3, 2]) + T[2, 3])
    return float(world.tcp_pose()[2, 3]) - lowest


@pytest.mark.parametrize('lead', [True, False], ids=['aimed', 'dropped-straight-down'])
def test_a_piece_let_go_at_speed_flies_into_the_chute(gantry_urdf: Path, lead: bool) -> None:
    config = SimConfig(spawn=SpawnConfig(rate_per_min=0.0))
    world = SimWorld(config, make_mount(gantry_urdf, vacuum_model()), CHUTE,
                     np.random.default_rng(7))
    world.setup()
    try:
        oid = spawn_settled(world, Material.STONE, -0.8)
        pass_start_s = _carry_then_pass(world, oid)
        hang = _hang_m(world, oid)
        velocity = np.array([0.0, SPEED_MPS, 0.0])
        over_centre = np.array([RIM[0], RIM[1], PASS_Z_M])
        lead_m = float(landing_offset_m(OPENING, over_centre, velocity, hang)[1])
        # aimed: let go where the fall carries the piece onto the chute's centre; else right
        # over the centre, which a piece at this speed overshoots
        detach = over_centre - np.array([0.0, lead_m if lead else 0.0, 0.0])
        assert lands_inside(OPENING, detach, velocity, (hang,), 0.05) is lead
        t_detach = pass_start_s + (detach[1] - (RIM[1] - 0.5)) / SPEED_MPS
        world.run_until(t_detach - world.gripper.model.open_time_s)
        world.gripper.command(GripperCommand.vacuum(0.0))
        world.run_until(t_detach + 2.0)
        ends = [(e.kind, e.bin_name) for e in world.events if e.object_id == oid and
                e.kind in (EventKind.PLACED, EventKind.DROPPED)]
        assert ends == ([(EventKind.PLACED, 'stone')] if lead else [(EventKind.DROPPED, '')])
    finally:
        world.close()
