"""The one cell of a line: each robot's bins at its offset, tagged; the belt is the first's."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from raapwaste_robots.line import line_cell, line_material_bins, shifted, station_bin
from raapwaste_robots.loader import load_cell


def test_a_line_of_one_is_the_robots_own_cell() -> None:
    cell = load_cell(name='ur5e')
    one = line_cell([cell], [0.0])
    assert one.bins.keys() == cell.bins.keys()
    assert [s.name for s in one.static] == [s.name for s in cell.static]
    assert line_material_bins([cell]) == {m: (b,) for m, b in cell.material_bins.items()}


def test_each_further_robot_brings_its_bins_and_their_walls_moved_and_tagged() -> None:
    delta, ur5e = load_cell(name='delta'), load_cell(name='ur5e')
    line = line_cell([delta, ur5e], [0.0, 2.0])
    for name, T in ur5e.bins.items():
        tagged = station_bin(name, 1)
        assert tagged == f'{name}@2'
        np.testing.assert_allclose(line.bins[tagged], shifted(T, 2.0))
        np.testing.assert_allclose(line.bin_sizes_m[tagged], ur5e.bin_sizes_m[name])
    assert delta.bins.keys() <= line.bins.keys()
    walls = [s for s in line.static if s.name.startswith('bin_stone@2#')]
    assert len(walls) == len([s for s in ur5e.static if s.name.startswith('bin_stone#')]) > 0
    frames = [s.name for s in line.static if '#' not in s.name]
    assert frames == [s.name for s in delta.static if '#' not in s.name]  # one belt frame
    assert line_material_bins([delta, ur5e])['stone'] == ('bin_stone', 'bin_stone@2')


def test_robots_too_close_for_their_bins_are_refused() -> None:
    cell = load_cell(name='delta')
    with pytest.raises(ValueError, match='overlap'):
        line_cell([cell, cell], [0.0, 0.3])


def test_a_robot_on_another_belt_is_refused() -> None:
    cell = load_cell(name='delta')
    other = dataclasses.replace(cell, belt_speed_mps=0.5)
    with pytest.raises(ValueError, match='belt'):
        line_cell([cell, other], [0.0, 2.0])
    with pytest.raises(ValueError, match='one offset per cell'):
        line_cell([cell, cell], [0.0])


def test_a_line_names_its_robots_and_gives_each_its_value() -> None:
    from raapwaste_robots.line import station_name, station_values

    assert [station_name(k, 3) for k in range(3)] == ['robot1', 'robot2', 'robot3']
    assert station_name(0, 1) == ''  # a robot alone: the root namespace
    assert station_values('shared', 2, 'cell') == ('shared', 'shared')
    assert station_values('delta, ur5e', 2, 'cell') == ('delta', 'ur5e')
    for bad in ('delta,ur5e,gantry', 'delta,'):
        with pytest.raises(ValueError, match='cell'):
            station_values(bad, 2, 'cell')
