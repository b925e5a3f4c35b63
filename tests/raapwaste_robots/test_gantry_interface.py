"""The gantry is added through the interface only: discovered from config, no code edits."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

import raapwaste_robots
from raapwaste_robots import DisplayableRobot, RobotModel, available_robots, load_robot

PACKAGE = Path(raapwaste_robots.__file__).parent
REPO = PACKAGE.parent


def test_loader_discovers_a_robot_from_its_yaml_alone(tmp_path: Path) -> None:
    (tmp_path / 'config' / 'robots').mkdir(parents=True)
    (tmp_path / 'config' / 'cells').mkdir(parents=True)
    for name in ('gantry.yaml', 'grippers.yaml'):
        shutil.copy(REPO / 'config' / 'robots' / name, tmp_path / 'config' / 'robots' / name)
    # its own cell: where it places (a robot and the cell laid out for it)
    shutil.copy(REPO / 'config' / 'cells' / 'gantry.yaml', tmp_path / 'config' / 'cells')
    shutil.copytree(REPO / 'urdf', tmp_path / 'urdf')
    assert available_robots(tmp_path / 'config') == ('gantry',)
    gantry = load_robot('gantry', config_dir=tmp_path / 'config', cell='gantry')
    assert isinstance(gantry, RobotModel)
    assert isinstance(gantry, DisplayableRobot)
    assert gantry.joint_names == ('gantry_x', 'gantry_y', 'gantry_z', 'gantry_rz')


def test_no_other_module_imports_or_registers_the_gantry() -> None:
    for source in PACKAGE.glob('*.py'):
        if source.name != 'gantry.py':
            text = source.read_text()
            assert 'GantryModel' not in text and 'raapwaste_robots.gantry' not in text, source


def test_gantry_fk_ik_and_collision_shapes_come_from_urdf_and_yaml() -> None:
    gantry = load_robot('gantry', gripper='finger')
    q = np.array([0.2, -0.1, 0.3, 1.0])
    assert np.allclose(gantry.ik(gantry.fk(q)).solutions[0], q)
    names = [s.name for s in gantry.collision_shapes(q)]
    assert names[:4] == ['bridge_link', 'carriage_link', 'column_link', 'wrist_link']
    assert 'gripper' in names
