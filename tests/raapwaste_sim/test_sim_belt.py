"""The belt carries objects along +x at the configured speed; arrivals spawn by themselves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sim_testing import make_world

from raapwaste_robots.materials import Material
from raapwaste_sim.config import BeltConfig, SimConfig, SpawnConfig
from raapwaste_sim.errors import SimNotConnectedError
from raapwaste_sim.events import EventKind
from raapwaste_sim.materials import MATERIALS
from raapwaste_sim.world import SimWorld


@pytest.mark.parametrize('speed_mps', [0.35, 0.2])
def test_objects_ride_at_belt_speed(gantry_urdf: Path, speed_mps: float) -> None:
    config = SimConfig(belt=BeltConfig(speed_mps=speed_mps),
                       spawn=SpawnConfig(rate_per_min=0.0))
    with make_world(gantry_urdf, config) as world:
        ids = [world.spawn(world.make_object(m, y_m=y, yaw_rad=0.3 * i), x_m=-4.0 + 0.4 * i)
               for i, (m, y) in enumerate([(Material.STONE, 0.0), (Material.WOOD, 0.15),
                                           (Material.PLASTIC, -0.2)])]
        world.step(120)  # let them settle on the slats
        before = {i: world.object_pose(i)[:3, 3] for i in ids}
        world.step(480)  # 2 s, across slat boundaries
        for i in ids:
            moved = world.object_pose(i)[:3, 3] - before[i]
            assert moved[0] == pytest.approx(2.0 * speed_mps, rel=0.01)
            assert abs(moved[1]) < 0.005 and abs(moved[2]) < 0.002
            assert world.object_velocity(i)[0] == pytest.approx(speed_mps, rel=0.01)


def test_object_past_the_end_leaves_the_belt(world: SimWorld) -> None:
    oid = world.spawn(world.make_object(Material.WOOD), x_m=world.config.belt.end_x_m - 0.2)
    world.step(240 * 2)
    kinds = [e.kind for e in world.events if e.object_id == oid]
    assert kinds == [EventKind.SPAWNED, EventKind.LEFT_BELT]


def test_poisson_arrivals_spawn_on_the_belt_reproducibly(gantry_urdf: Path) -> None:
    config = SimConfig(spawn=SpawnConfig(rate_per_min=60.0))
    runs = []
    for _ in range(2):
        with make_world(gantry_urdf, config, seed=5) as world:
            world.run_until(20.0)
            runs.append([(e.object_id, e.material, round(e.t_s, 6)) for e in world.events
                         if e.kind is EventKind.SPAWNED])
            positions = [world.object_pose(i)[:3, 3] for i in world.object_ids()]
    assert runs[0] == runs[1]
    assert 8 <= len(runs[0]) <= 40  # 20 expected
    assert all(abs(p[1]) < 0.3 and -0.05 < p[2] < 0.1 for p in positions)


def test_world_refuses_use_before_setup(gantry_urdf: Path) -> None:
    world = make_world(gantry_urdf)
    with pytest.raises(SimNotConnectedError):
        world.step()
    np.testing.assert_allclose(world.joint_state().positions, [0.0, 0.0, 0.3])


def test_bodies_of_finished_pieces_serve_the_next_pieces(gantry_urdf: Path) -> None:
    config = SimConfig(spawn=SpawnConfig(rate_per_min=0.0, shape_bank_size=2))
    with make_world(gantry_urdf, config) as world:
        end_x = world.config.belt.end_x_m
        seen = []
        for material in [Material.STONE, Material.WOOD, Material.PLASTIC] * 5:
            spec = world.make_object(material)
            oid = world.spawn(spec, x_m=end_x - 0.2)
            body = world._pieces.body_id(oid)
            mass, friction = world._pb.getDynamicsInfo(body, -1)[:2]
            assert mass == pytest.approx(spec.mass_kg)
            assert friction == pytest.approx(MATERIALS[material].friction)
            colour = world._pb.getVisualShapeData(body)[0][7]
            assert colour == pytest.approx(spec.rgba)
            seen.append(body)
            world.step(240 * 3)  # off the belt's end, and out of play
            assert EventKind.LEFT_BELT in [e.kind for e in world.events if e.object_id == oid]
            assert oid not in world.object_ids()
        assert world.engine_bodies <= 2
        assert len(set(seen)) <= 2
