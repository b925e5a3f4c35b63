"""Still pieces ride the belt kinematically and wake when something nears: same outcomes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sim_testing import BASE_Z_M, CELL, make_mount

from raapwaste_robots.materials import Material
from raapwaste_sim.config import SimConfig, SpawnConfig
from raapwaste_sim.controller import TrajectoryGoal
from raapwaste_sim.events import EventKind
from raapwaste_sim.gripper import GripperCommand
from raapwaste_sim.riding import RidingConfig, Wakers, gaps_m
from raapwaste_sim.trajectory import TrajectoryPoint
from raapwaste_sim.world import SimWorld

V = 0.35


def _wakers(boxes: list[tuple[tuple[float, ...], tuple[float, ...]]] = (),
            spheres: list[tuple[tuple[float, ...], float]] = ()) -> Wakers:
    return Wakers(np.array([b[0] for b in boxes]).reshape(-1, 3),
                  np.array([b[1] for b in boxes]).reshape(-1, 3), np.zeros(len(boxes)),
                  np.array([s[0] for s in spheres]).reshape(-1, 3),
                  np.array([s[1] for s in spheres]), np.zeros(len(spheres)))


def test_gaps_to_boxes_and_spheres() -> None:
    centres = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    radii = np.array([0.1, 0.1])
    box = ((0.3, -0.1, -0.1), (0.5, 0.1, 0.1))
    np.testing.assert_allclose(gaps_m(centres, radii, _wakers([box])), [0.2, 0.4])
    np.testing.assert_allclose(gaps_m(centres, radii, _wakers(spheres=[((0.0, 0.5, 0.0), 0.1)])),
                               [0.3, np.hypot(1.0, 0.5) - 0.2])
    assert np.isinf(gaps_m(centres, radii, _wakers())).all()


def test_riding_config_names_the_bad_margin() -> None:
    with pytest.raises(ValueError, match='riding.sleep_margin_m'):
        RidingConfig(wake_margin_m=0.2, sleep_margin_m=0.1)


def _world(urdf: Path, riding: RidingConfig | None = None, rate_per_min: float = 0.0,
           seed: int = 7) -> SimWorld:
    return SimWorld(SimConfig(spawn=SpawnConfig(rate_per_min=rate_per_min)), make_mount(urdf),
                    CELL, np.random.default_rng(seed), riding=riding)


def test_still_pieces_sleep_and_still_ride_at_belt_speed(gantry_urdf: Path) -> None:
    with _world(gantry_urdf) as world:
        ids = [world.spawn(world.make_object(m, y_m=y), x_m=-4.0 + 0.4 * i)
               for i, (m, y) in enumerate([(Material.STONE, 0.0), (Material.WOOD, 0.15)])]
        world.step(240)
        assert world.riding_counts['riding'] == 2
        before = {i: world.object_pose(i)[:3, 3] for i in ids}
        world.step(480)
        for i in ids:
            moved = world.object_pose(i)[:3, 3] - before[i]
            assert moved[0] == pytest.approx(2.0 * V, abs=1e-9)
            assert abs(moved[1]) < 1e-9 and abs(moved[2]) < 1e-9
            np.testing.assert_allclose(world.object_velocity(i), [V, 0.0, 0.0])


def test_a_riding_piece_wakes_before_the_tcp_reaches_it_and_is_picked(
        gantry_urdf: Path) -> None:
    with _world(gantry_urdf) as world:
        oid = world.spawn(world.make_object(Material.STONE, y_m=0.0), x_m=-1.0)
        world.step(240)
        assert world.riding_counts['riding'] == 1
        p = world.object_pose(oid)[:3, 3]
        top = float(world.client.rayTest([p[0], p[1], 0.5], [p[0], p[1], -0.2])[0][3][2])
        tool = world.tcp_pose()[2, 3] + world.joint_state().positions[2] - BASE_Z_M

        def at(t: float, z: float, moving: bool = True) -> TrajectoryPoint:
            return TrajectoryPoint((p[0] + V * t, p[1], BASE_Z_M + tool - z), t,
                                   velocities=(V, 0.0, 0.0) if moving else (0.0, 0.0, 0.0))
        handle = world.controller.submit(TrajectoryGoal(('x', 'y', 'z'), (
            at(1.0, top + 0.06), at(1.5, top - 0.001), at(2.5, top + 0.2, moving=False))),
            world.t_s, world.joint_state().positions)
        assert handle.result is None  # accepted
        world.gripper.command(GripperCommand.vacuum(-60_000.0))
        world.run_until(world.t_s + 1.6)
        assert world.riding_counts['woken'] >= 1
        assert world.gripper.held_object_id == oid


def _events_past_the_end(urdf: Path, riding: RidingConfig) -> list[tuple[EventKind, float]]:
    with _world(urdf, riding) as world:
        oid = world.spawn(world.make_object(Material.WOOD), x_m=world.config.belt.end_x_m - 1.0)
        world.run_until(5.0)
        return [(e.kind, e.t_s) for e in world.events if e.object_id == oid]


def test_a_riding_piece_leaves_the_belt_when_a_dynamic_one_does(gantry_urdf: Path) -> None:
    dynamic = _events_past_the_end(gantry_urdf, RidingConfig(enabled=False))
    riding = _events_past_the_end(gantry_urdf, RidingConfig())
    assert [k for k, _ in riding] == [k for k, _ in dynamic] == [EventKind.SPAWNED,
                                                                 EventKind.LEFT_BELT]
    assert riding[1][1] == pytest.approx(dynamic[1][1], abs=0.02)


def test_poisson_trial_outcomes_match_the_all_dynamic_world(gantry_urdf: Path) -> None:
    """Unattended arrivals: every piece rides off the end, at the same times either way."""
    runs = []
    for riding in (RidingConfig(enabled=False), RidingConfig()):
        with _world(gantry_urdf, riding, rate_per_min=60.0, seed=3) as world:
            world.run_until(30.0)
            runs.append([(e.object_id, e.kind, e.t_s) for e in world.events])
    assert [(i, k) for i, k, _ in runs[0]] == [(i, k) for i, k, _ in runs[1]]
    assert any(k is EventKind.LEFT_BELT for _, k, _ in runs[1])
    np.testing.assert_allclose([t for _, _, t in runs[0]], [t for _, _, t in runs[1]], atol=0.02)
