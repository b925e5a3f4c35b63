"""CDW pieces and Poisson arrivals: sizes, grippability, masses, rate, reproducibility."""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
import pytest

from raapwaste_robots.materials import Material, parse_material
from raapwaste_sim.config import SpawnConfig
from raapwaste_sim.errors import SimConfigError
from raapwaste_sim.materials import MATERIALS
from raapwaste_sim.objects import ObjectGenerator


def draw(n: int, seed: int = 3, **kwargs: object) -> list:
    gen = ObjectGenerator(SpawnConfig(**kwargs), np.random.default_rng(seed))  # type: ignore
    return [gen.next() for _ in range(n)]


def test_pieces_are_25_to_150_mm_with_a_grippable_dimension() -> None:
    for spec in draw(300):
        extents = spec.shape.extents_m
        assert 0.025 - 1e-9 <= extents.max() <= 0.15 + 1e-9
        assert sorted(extents)[1] <= 0.08 + 1e-9  # the finger closes across it (≤ 85 mm)
        assert extents[2] == pytest.approx(extents.min())  # flattest side down


def test_piece_frame_is_its_centroid_and_mass_is_density_times_volume() -> None:
    for spec in draw(20):
        size = spec.shape.extents_m.max()
        assert np.linalg.norm(spec.shape.vertices_m.mean(axis=0)) < 0.3 * size
        assert spec.mass_kg == pytest.approx(
            MATERIALS[spec.material].density_kg_m3 * spec.shape.volume_m3)


def test_triangles_face_outward() -> None:
    shape = draw(1)[0].shape
    tri = shape.vertices_m[shape.triangles]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum('ij,ij->i', normals, tri.mean(axis=1)) > 0.0)


def test_same_seed_same_trial_other_seed_other_trial() -> None:
    a, b, c = draw(30, seed=11), draw(30, seed=11), draw(30, seed=12)
    assert [s.arrival_t_s for s in a] == [s.arrival_t_s for s in b]
    assert [s.material for s in a] == [s.material for s in b]
    assert all(np.array_equal(x.shape.vertices_m, y.shape.vertices_m) for x, y in zip(a, b))
    assert [s.arrival_t_s for s in a] != [s.arrival_t_s for s in c]


@pytest.mark.parametrize('rate_per_min', [10.0, 20.0, 30.0])
def test_arrivals_have_the_placement_rate_and_poisson_counts(rate_per_min: float) -> None:
    specs = draw(6000, rate_per_min=rate_per_min)
    times = np.array([s.arrival_t_s for s in specs])
    gaps = np.diff(times)
    assert np.all(gaps > 0.0)
    measured = 60.0 * len(times) / times[-1]
    assert measured == pytest.approx(rate_per_min, rel=0.05)
    counts = np.bincount((times // 60.0).astype(int))[:-1]  # per full minute
    assert counts.var() / counts.mean() == pytest.approx(1.0, abs=0.3)  # Poisson: var = mean
    assert gaps.std() / gaps.mean() == pytest.approx(1.0, abs=0.08)  # exponential gaps


def test_lateral_position_is_normal_and_clipped() -> None:
    ys = np.array([s.y_m for s in draw(3000, lateral_sigma_m=0.05, lateral_limit_m=0.12)])
    assert abs(ys.mean()) < 0.005
    assert ys.std() == pytest.approx(0.05, rel=0.1)
    assert np.abs(ys).max() <= 0.12


def test_material_distribution_is_configurable() -> None:
    probs = MappingProxyType({Material.STONE: 0.7, Material.WOOD: 0.3, Material.PLASTIC: 0.0})
    mats = [s.material for s in draw(2000, material_probs=probs)]
    assert Material.PLASTIC not in mats
    assert mats.count(Material.STONE) / len(mats) == pytest.approx(0.7, abs=0.04)


def test_later_pieces_reuse_the_shapes_of_the_first() -> None:
    specs = draw(400, shape_bank_size=8)
    assert [s.shape_index for s in specs[:8]] == list(range(8))
    assert {s.shape_index for s in specs[8:]} == set(range(8))
    unbanked = draw(8)  # within the bank: the shapes of a trial before there was a bank
    assert all(np.array_equal(a.shape.vertices_m, b.shape.vertices_m)
               for a, b in zip(specs, unbanked))
    for index in range(8):
        same = [s for s in specs if s.shape_index == index]
        assert all(s.shape is same[0].shape for s in same)
        assert len({s.rgba for s in same}) == len(same)  # the colour is each piece's own
    shapes = {s.shape_index: s.shape.vertices_m for s in specs}
    assert not np.array_equal(shapes[0], shapes[1])


def test_rate_zero_gives_no_arrivals() -> None:
    assert draw(1, rate_per_min=0.0) == [None]


@pytest.mark.parametrize(('kwargs', 'name'), [
    ({'rate_per_min': -1.0}, 'spawn.rate_per_min'),
    ({'size_min_m': 0.2, 'size_max_m': 0.1}, 'spawn.size_max_m'),
    ({'material_probs': MappingProxyType({Material.STONE: 0.0})}, 'spawn.material_probs'),
    ({'lateral_sigma_m': float('nan')}, 'spawn.lateral_sigma_m'),
    ({'shape_bank_size': 0}, 'spawn.shape_bank_size'),
])
def test_bad_spawn_config_names_the_parameter(kwargs: dict, name: str) -> None:
    with pytest.raises(SimConfigError, match=name.replace('.', r'\.')):
        SpawnConfig(**kwargs)


def test_parse_material_names_allowed_values() -> None:
    assert parse_material(' Wood ') is Material.WOOD
    with pytest.raises(ValueError, match='stone, wood, plastic'):
        parse_material('glass')
