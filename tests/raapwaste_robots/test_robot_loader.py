"""Loading robots, grippers and the cell from config; bad values name the key and range."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from raapwaste_robots import (
    RobotConfigError,
    available_robots,
    load_cell,
    load_gripper,
    load_robot,
)

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture()
def config_copy(tmp_path: Path) -> Path:
    shutil.copytree(REPO / 'config', tmp_path / 'config')
    shutil.copytree(REPO / 'urdf', tmp_path / 'urdf')
    return tmp_path / 'config'


def test_every_robot_and_gripper_loads() -> None:
    assert set(available_robots()) >= {'ur5e', 'delta', 'gantry'}
    for name in available_robots():
        for gripper in ('vacuum', 'finger'):
            robot = load_robot(name, gripper=gripper)
            assert robot.name == name
            assert robot.gripper.kind.value == gripper
            limits = robot.limits
            assert np.all(limits.acceleration > 0) and np.all(limits.jerk > 0)


def test_ur5e_limits_are_the_data_sheet_speed() -> None:
    robot = load_robot('ur5e')
    assert np.allclose(robot.limits.velocity, np.pi)


def test_gripper_models_are_separate_from_robots() -> None:
    vacuum, finger = load_gripper('vacuum'), load_gripper('finger')
    assert vacuum.cup_radius_m > 0 and vacuum.opening_max_m == 0
    assert finger.opening_max_m >= 0.15
    assert finger.close_time_s > 0 and vacuum.open_time_s > 0
    assert vacuum.flange_T_tcp[2, 3] > 0


def test_cell_has_belt_bins_material_map_and_camera() -> None:
    cell = load_cell()
    assert cell.belt_length_m == 10.0 and cell.belt_x_min_m == -5.0
    assert cell.belt_speed_mps == 0.35
    assert set(cell.material_bins) == {'stone', 'wood', 'plastic'}
    assert set(cell.material_bins.values()) <= set(cell.bins)
    assert cell.camera is not None and (cell.camera.width_px, cell.camera.height_px) == (640, 480)
    belt = next(s for s in cell.static if s.name == 'belt')
    assert belt.conveyor_T_shape[2, 3] + belt.params[2] / 2 == pytest.approx(0.0)


def test_every_place_configuration_is_above_its_bin() -> None:
    cell = load_cell()
    for name in available_robots():
        robot = load_robot(name)  # in the shared cell
        assert set(robot.place_configurations) == set(cell.bins)
        for bin_name, q in robot.place_configurations.items():
            tcp = robot.fk(q)[:3, 3]
            assert np.allclose(tcp[:2], cell.bins[bin_name][:2, 3], atol=1e-3)
            assert tcp[2] > cell.bins[bin_name][2, 3]


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


@pytest.mark.parametrize('old, new, key', [
    ('velocity: [3.141592653589793,', 'velocity: [-1.0,', 'robot.limits.velocity[0]'),
    ('acceleration: [10.0,', 'acceleration: [.nan,', 'robot.limits.acceleration[0]'),
    ('jerk: [100.0, 100.0, 100.0, 80.0, 80.0, 80.0]', 'jerk: [50.0, 50.0]', 'robot.limits.jerk'),
    ('d1_m: 0.1625', 'd1_m: -3.0', 'robot.kinematics.d1_m'),
    ('reach_m: 0.85', "reach_m: 'far'", 'robot.workspace.reach_m'),
    ('home: [-0.3007,', 'home: [9.0,', 'robot.home'),
])
def test_bad_robot_value_names_the_key_and_range(config_copy: Path, old: str, new: str,
                                                  key: str) -> None:
    _edit(config_copy / 'robots' / 'ur5e.yaml', old, new)
    with pytest.raises(RobotConfigError, match=key.replace('[', r'\[').replace(']', r'\]')):
        load_robot('ur5e', config_dir=config_copy)


def test_the_finger_model_times_its_moves_by_the_distance() -> None:
    finger, vacuum = load_gripper('finger'), load_gripper('vacuum')
    assert finger.stroke_m == pytest.approx(finger.opening_max_m - finger.opening_min_m)
    assert finger.travel_time_s(finger.stroke_m) == pytest.approx(finger.close_time_s)
    assert finger.grasp_close_s == pytest.approx(
        finger.close_time_s * finger.preshape_margin_m / finger.stroke_m)
    assert finger.release_open_s == pytest.approx(
        finger.open_time_s * finger.preshape_margin_m / finger.stroke_m)
    assert finger.preshape_opening_m(0.05) == pytest.approx(0.05 + finger.preshape_margin_m)
    # a cup seals and vents in its own times, whatever the distance
    assert (vacuum.grasp_close_s, vacuum.release_open_s) == (vacuum.close_time_s,
                                                             vacuum.open_time_s)


@pytest.mark.parametrize('height_m, tip_m', [(0.0, 0.005), (float('nan'), 0.005),
                                             (0.04, 0.005), (0.15, 0.05)])
def test_the_fingertips_centre_the_pads_on_a_tall_piece(height_m: float, tip_m: float) -> None:
    assert load_gripper('finger').finger_tip_height_m(height_m) == pytest.approx(tip_m)


@pytest.mark.parametrize('old, new, key', [
    ('pad_width_m: 0.02', 'pad_width_m: 0.0', 'pad_width_m'),
    ('preshape_margin_m: 0.02', 'preshape_margin_m: 0.2', 'preshape_margin_m'),
])
def test_a_finger_gripper_without_its_geometry_is_refused(config_copy: Path, old: str,
                                                          new: str, key: str) -> None:
    _edit(config_copy / 'robots' / 'grippers.yaml', old, new)
    with pytest.raises(RobotConfigError, match=rf'grippers\.finger\.{key}'):
        load_gripper('finger', config_dir=config_copy)


def test_bad_gripper_value_names_the_key(config_copy: Path) -> None:
    _edit(config_copy / 'robots' / 'grippers.yaml', 'close_time_s: 0.12', 'close_time_s: 99')
    with pytest.raises(RobotConfigError, match=r'grippers\.vacuum\.close_time_s.*\[0\.0, 5\.0\]'):
        load_robot('ur5e', config_dir=config_copy)


def test_bad_cell_value_names_the_key(config_copy: Path) -> None:
    _edit(config_copy / 'cells' / 'shared.yaml', 'stone: bin_stone', 'stone: bin_gold')
    with pytest.raises(RobotConfigError, match=r'cell\.material_bins\.stone'):
        load_cell(config_copy)


def test_unknown_robot_and_gripper_are_config_errors() -> None:
    with pytest.raises(RobotConfigError, match='known robots'):
        load_robot('abb_irb')
    with pytest.raises(RobotConfigError, match='tool_offsets'):
        load_robot('ur5e', gripper='magnet')


def test_bad_model_class_is_a_config_error(config_copy: Path) -> None:
    _edit(config_copy / 'robots' / 'ur5e.yaml', 'raapwaste_robots.ur5e:UR5eModel',
          'raapwaste_robots.ur5e:Nope')
    with pytest.raises(RobotConfigError, match='robot.model'):
        load_robot('ur5e', config_dir=config_copy)


@pytest.mark.parametrize('name', ['ur5e', 'delta', 'gantry'])
def test_every_urdf_loads_in_pinocchio_and_drives_the_flange(name: str) -> None:
    pin = pytest.importorskip('pinocchio')
    robot = load_robot(name)
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    data = model.createData()
    flange = model.getFrameId(robot.spec.flange_link)
    q = robot.home
    positions = robot.stand_in_joint_positions(q)
    pin_q = np.array([positions[model.names[i]] for i in range(1, model.njoints)])
    pin.framesForwardKinematics(model, data, pin_q)
    assert np.allclose(data.oMf[flange].homogeneous, robot.flange_in_base(q), atol=1e-9)
