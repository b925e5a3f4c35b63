"""Every cell file is a layout its robots can sort in; the motion profiles set the rate limits."""

from __future__ import annotations

import numpy as np
import pytest

from raapwaste_robots import available_robots, load_cell, load_robot
from raapwaste_robots.cell_check import LARGEST_PIECE_M, check_cell, place_configuration
from raapwaste_robots.config import read_parameters
from raapwaste_robots.loader import DEFAULT_CONFIG_DIR, available_cells
from raapwaste_robots.model import RobotConfigError


def _layouts() -> list[tuple[str, str]]:
    """(cell, robot) for every robot a cell file has place configurations for."""
    out = []
    for cell in available_cells():
        sec = read_parameters(DEFAULT_CONFIG_DIR / 'cells' / f'{cell}.yaml', 'cell')
        out += [(cell, robot) for robot in sec.section('place_configurations').keys()]
    return out


def test_every_robot_has_a_cell_of_its_own_and_the_shared_one() -> None:
    layouts = set(_layouts())
    for robot in available_robots():
        assert (robot, robot) in layouts
        assert ('shared', robot) in layouts


@pytest.mark.parametrize('cell, robot', _layouts())
def test_each_cell_file_loads_and_passes_its_reachability_and_clearance_check(
        cell: str, robot: str) -> None:
    layout = load_cell(name=cell)
    model = load_robot(robot, cell=cell)
    assert layout.name == cell
    assert set(model.place_configurations) == set(layout.bins)
    assert check_cell(layout, model) == []


def _moved_bin(cell: str, name: str, xyz: tuple[float, float, float]) -> object:
    layout = load_cell(name=cell)
    from dataclasses import replace

    from raapwaste_robots.loader import _bin_walls
    bins = dict(layout.bins)
    bins[name] = bins[name].copy()
    bins[name][:3, 3] = xyz
    static = tuple(s for s in layout.static if not s.name.startswith(name + '#'))
    static += tuple(_bin_walls(name, bins[name], layout.bin_sizes_m[name],
                               layout.bin_walls_m[name]))
    return replace(layout, bins=bins, static=static)


@pytest.mark.parametrize('xyz, problem', [
    ((0.0, -0.2, -0.1), 'over the belt'),
    ((0.0, -0.5, -0.1), 'touches'),           # into another bin, or the UR5e's pedestal
    ((0.0, -0.3, -0.1), 'touches belt_frame'),
])
def test_a_bin_over_the_belt_or_into_the_cell_is_a_problem(xyz: tuple[float, float, float],
                                                          problem: str) -> None:
    layout = _moved_bin('ur5e', 'bin_stone', xyz)
    robot = load_robot('ur5e', cell='ur5e')
    found = [str(p) for p in check_cell(layout, robot)]  # type: ignore[arg-type]
    assert any(problem in p for p in found), found


def test_a_place_configuration_off_its_bin_is_a_problem() -> None:
    layout = load_cell(name='ur5e')
    robot = load_robot('ur5e', cell='shared')  # the shared cell's configurations: other bins
    found = [str(p) for p in check_cell(layout, robot)]
    assert any('overhangs the opening' in p for p in found), found


def test_the_place_configurations_are_over_the_bins_and_the_tool_as_at_home() -> None:
    layout = load_cell(name='ur5e')
    robot = load_robot('ur5e', cell='ur5e')
    for name, q in robot.place_configurations.items():
        tcp = robot.fk(q)
        assert np.allclose(tcp[:2, 3], layout.bins[name][:2, 3], atol=2e-3)
        assert tcp[2, 3] - layout.bins[name][2, 3] > LARGEST_PIECE_M
        assert np.allclose(tcp[:3, :3], robot.fk(robot.home)[:3, :3], atol=1e-3)
        again = place_configuration(robot, layout, name, tcp[2, 3] - layout.bins[name][2, 3])
        assert again is not None and np.allclose(again, q, atol=1e-3)


def test_a_cell_without_the_robot_is_refused_naming_what_it_is_laid_out_for() -> None:
    with pytest.raises(RobotConfigError, match=r"no place configurations for robot 'delta'.*"
                                               r"ur5e"):
        load_robot('delta', cell='ur5e')
    with pytest.raises(RobotConfigError, match='known cells'):
        load_robot('ur5e', cell='nowhere')


def test_the_ur5e_accelerates_its_big_joints_at_10_by_default_and_5_when_conservative() -> None:
    default = load_robot('ur5e').limits
    conservative = load_robot('ur5e', motion_profile='conservative').limits
    assert default.acceleration.tolist() == [10.0, 10.0, 10.0, 8.0, 8.0, 8.0]
    assert conservative.acceleration.tolist() == [5.0, 5.0, 5.0, 8.0, 8.0, 8.0]
    assert conservative.jerk.tolist() == [50.0, 50.0, 50.0, 80.0, 80.0, 80.0]
    # a profile changes the rates only
    assert np.array_equal(default.lower, conservative.lower)
    assert np.array_equal(default.velocity, conservative.velocity)


@pytest.mark.parametrize('robot', available_robots())
def test_every_robot_takes_both_profiles(robot: str) -> None:
    for profile in ('default', 'conservative'):
        limits = load_robot(robot, motion_profile=profile).limits
        assert np.all(limits.acceleration > 0)
    with pytest.raises(RobotConfigError, match=r"no motion profile 'reckless'.*conservative"):
        load_robot(robot, motion_profile='reckless')
