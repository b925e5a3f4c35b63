"""Scripted pick and place through the controller: attach rules, release, ground-truth events."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sim_testing import BASE_Z_M, CELL, finger_model, make_world

from raapwaste_robots.materials import Material
from raapwaste_sim.controller import GoalStatus, TrajectoryGoal
from raapwaste_sim.events import EventKind, ObjectPhase
from raapwaste_sim.gripper import GripperCommand, GripperCommandError
from raapwaste_sim.trajectory import TrajectoryPoint
from raapwaste_sim.world import SimWorld

V = 0.35


def joints_for_tcp(world: SimWorld, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Gantry IK: TCP = (x, y, BASE_Z - d - tool length)."""
    tool = world.tcp_pose()[2, 3] + world.joint_state().positions[2] - BASE_Z_M
    return (x, y, BASE_Z_M + tool - z)


def surface_below(world: SimWorld, x: float, y: float) -> float:
    hit = world.client.rayTest([x, y, 0.5], [x, y, -0.2])[0]
    return float(hit[3][2])


def pick_goal(world: SimWorld, oid: int, bin_xy: tuple[float, float],
              grip_z_offset: float = 0.0, y_offset: float = 0.0,
              x_offset: float = 0.0) -> TrajectoryGoal:
    """Intercept the object, descend while tracking the belt, lift, move over the bin."""
    p = world.object_pose(oid)[:3, 3]
    x0, y0 = p[0] + x_offset, p[1] + y_offset
    z_touch = surface_below(world, p[0], p[1]) + grip_z_offset

    def at(t: float, z: float, moving: bool = True) -> TrajectoryPoint:
        return TrajectoryPoint(joints_for_tcp(world, x0 + V * t, y0, z), t,
                               velocities=(V, 0.0, 0.0) if moving else None)

    points = (at(1.0, z_touch + 0.06), at(1.5, z_touch - 0.001), at(1.8, z_touch - 0.001),
              at(2.3, z_touch + 0.15),
              TrajectoryPoint(joints_for_tcp(world, bin_xy[0], bin_xy[1], 0.1), 3.8,
                              velocities=(0.0, 0.0, 0.0)))
    return TrajectoryGoal(joint_names=('x', 'y', 'z'), points=points)


def spawn_settled(world: SimWorld, material: Material, x_m: float, yaw_rad: float = 0.4) -> int:
    oid = world.spawn(world.make_object(material, y_m=0.0, yaw_rad=yaw_rad), x_m=x_m)
    world.step(120)
    return oid


def test_vacuum_pick_and_place_into_the_right_bin(world: SimWorld) -> None:
    oid = spawn_settled(world, Material.STONE, -0.8)
    bin_xy = tuple(CELL.bins['stone'][:2, 3])
    handle = world.controller.submit(pick_goal(world, oid, bin_xy), world.t_s,
                                     world.joint_state().positions)
    world.gripper.command(GripperCommand.vacuum(-60_000.0))  # on early: attaches on touch
    world.run_until(world.t_s + 1.6)
    assert world.gripper.held_object_id == oid
    assert world.monitor.phase(oid) is ObjectPhase.HELD
    assert world.gripper.state().pressure_pa == pytest.approx(-60_000.0)
    world.run_until(world.t_s + 2.4)
    assert handle.status is GoalStatus.SUCCEEDED
    # Carried along: the object is at the TCP, over the bin.
    tcp = world.tcp_pose()[:3, 3]
    assert np.linalg.norm(world.object_pose(oid)[:2, 3] - tcp[:2]) < 0.03
    world.gripper.command(GripperCommand.vacuum(0.0))
    world.run_until(world.t_s + 2.0)
    kinds = [(e.kind, e.bin_name) for e in world.events if e.object_id == oid]
    assert kinds == [(EventKind.SPAWNED, ''), (EventKind.GRASPED, ''), (EventKind.RELEASED, ''),
                     (EventKind.PLACED, 'stone')]
    assert oid not in world.object_ids()  # finished objects leave the engine after a while


def test_vacuum_off_centre_is_a_miss(world: SimWorld) -> None:
    oid = spawn_settled(world, Material.WOOD, -0.8)
    world.controller.submit(pick_goal(world, oid, (0.0, 0.0), y_offset=0.03), world.t_s,
                            world.joint_state().positions)
    world.gripper.command(GripperCommand.vacuum(-60_000.0))
    world.run_until(world.t_s + 2.5)
    assert world.gripper.held_object_id == -1
    assert world.gripper.state().pressure_pa == pytest.approx(-6_000.0)  # open cup: no seal
    world.gripper.command(GripperCommand.vacuum(0.0))
    world.run_until(world.t_s + 0.5)
    missed = [e for e in world.events if e.kind is EventKind.MISSED]
    assert [e.object_id for e in missed] == [oid]


def test_vacuum_above_the_object_does_not_attach(world: SimWorld) -> None:
    oid = spawn_settled(world, Material.PLASTIC, -0.8)
    world.controller.submit(pick_goal(world, oid, (0.0, 0.0), grip_z_offset=0.03), world.t_s,
                            world.joint_state().positions)
    world.gripper.command(GripperCommand.vacuum(-60_000.0))
    world.run_until(world.t_s + 2.5)
    assert world.gripper.held_object_id == -1


def _finger_pick(world: SimWorld, oid: int, y_offset: float = 0.0) -> None:
    """Fingers around the piece (its middle dimension, <= 80 mm, along the closing axis x),
    tracking the belt, by 1.5 s from now."""
    T = world.object_pose(oid)
    xs = (world.object_spec(oid).shape.vertices_m @ T[:3, :3].T)[:, 0]
    goal = pick_goal(world, oid, tuple(CELL.bins['wood'][:2, 3]), grip_z_offset=-0.02,
                     x_offset=float(xs.max() + xs.min()) / 2.0, y_offset=y_offset)
    world.controller.submit(goal, world.t_s, world.joint_state().positions)
    world.run_until(world.t_s + 1.5)


def _misses(world: SimWorld) -> list[tuple[int, str]]:
    return [(e.object_id, e.detail) for e in world.events if e.kind is EventKind.MISSED]


def _the_one_miss(world: SimWorld, close_s: float) -> tuple[int, str]:
    """Close to grasp for ``close_s``: nothing held; open again: the one miss it reports."""
    world.gripper.command(GripperCommand.finger(0.0, grasp=True))
    world.run_until(world.t_s + close_s)
    assert world.gripper.held_object_id == -1
    world.gripper.command(GripperCommand.finger(0.085))
    world.step(1)
    [miss] = _misses(world)
    return miss


def test_finger_closes_on_an_object_between_the_fingers(gantry_urdf: Path) -> None:
    with make_world(gantry_urdf, gripper=finger_model()) as world:
        oid = spawn_settled(world, Material.WOOD, -0.8, yaw_rad=np.pi / 2)
        _finger_pick(world, oid)
        world.gripper.command(GripperCommand.finger(0.0, grasp=True))
        world.run_until(world.t_s + 0.3)
        assert world.gripper.held_object_id == oid
        assert 0.005 <= world.gripper.state().opening_m <= 0.085
        world.run_until(world.t_s + 2.5)
        world.gripper.command(GripperCommand.finger(0.085))
        world.run_until(world.t_s + 2.0)
        placed = [e for e in world.events if e.kind is EventKind.PLACED]
        assert [(e.object_id, e.bin_name) for e in placed] == [(oid, 'wood')]
        assert _misses(world) == []


def test_finger_squeezing_a_piece_off_its_centre_is_a_miss(gantry_urdf: Path) -> None:
    with make_world(gantry_urdf, gripper=finger_model()) as world:
        oid = spawn_settled(world, Material.WOOD, -0.8, yaw_rad=np.pi / 2)
        # the pads (20 mm wide) 25 mm beside the piece's centre, still on the piece
        _finger_pick(world, oid, y_offset=0.025)
        missed, detail = _the_one_miss(world, 0.4)
        assert missed == oid and 'beside the pads' in detail, detail


def test_a_finger_coming_down_on_the_piece_is_a_miss(gantry_urdf: Path) -> None:
    with make_world(gantry_urdf, gripper=finger_model()) as world:
        oid = spawn_settled(world, Material.WOOD, -0.8, yaw_rad=np.pi / 2)
        world.gripper.command(GripperCommand.finger(0.02))  # pre-shaped too narrow
        _finger_pick(world, oid)
        missed, detail = _the_one_miss(world, 0.3)
        assert missed == oid and 'came down on the piece' in detail, detail


def test_finger_closing_in_the_air_is_a_miss(gantry_urdf: Path) -> None:
    with make_world(gantry_urdf, gripper=finger_model()) as world:
        oid = spawn_settled(world, Material.STONE, -0.8)
        world.gripper.command(GripperCommand.finger(0.0, grasp=True))
        world.run_until(world.t_s + 0.5)
        world.gripper.command(GripperCommand.finger(0.085))
        world.step(1)
        assert world.gripper.held_object_id == -1
        assert [e.kind for e in world.events if e.object_id == oid] == [EventKind.SPAWNED]
        assert [e.object_id for e in world.events if e.kind is EventKind.MISSED] == [-1]


def test_a_pre_shape_only_moves_the_fingers(gantry_urdf: Path) -> None:
    with make_world(gantry_urdf, gripper=finger_model()) as world:
        world.gripper.command(GripperCommand.finger(0.03))
        world.run_until(world.t_s + 0.5)
        assert world.gripper.state().opening_m == pytest.approx(0.03)
        world.gripper.command(GripperCommand.finger(0.085))
        world.run_until(world.t_s + 0.5)
        assert _misses(world) == []


def test_released_over_the_belt_falls_back_and_drop_off_the_side_counts(
        world: SimWorld) -> None:
    oid = spawn_settled(world, Material.STONE, -0.8)
    # Carry it off the side of the belt and let go: it falls to the floor.
    goal = pick_goal(world, oid, (0.0, -0.7))
    world.controller.submit(goal, world.t_s, world.joint_state().positions)
    world.gripper.command(GripperCommand.vacuum(-60_000.0))
    world.run_until(world.t_s + 4.0)
    world.gripper.command(GripperCommand.vacuum(0.0))
    world.run_until(world.t_s + 2.0)
    last = [e for e in world.events if e.object_id == oid][-1]
    assert last.kind is EventKind.DROPPED and last.detail == 'dropped after a grasp'


@pytest.mark.parametrize('command', [GripperCommand.finger(0.05),
                                     GripperCommand.vacuum(-200_000.0),
                                     GripperCommand.vacuum(float('nan'))])
def test_vacuum_rejects_commands_that_do_not_fit(world: SimWorld,
                                                 command: GripperCommand) -> None:
    with pytest.raises(GripperCommandError):
        world.gripper.command(command)
