"""Helpers of the raapwaste_sim tests: a gantry URDF of our own, grippers, a cell, a world."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from raapwaste_robots.model import CellDescription, GripperKind, GripperModel
from raapwaste_sim.config import SimConfig, SpawnConfig
from raapwaste_sim.mount import RobotMount
from raapwaste_sim.world import SimWorld

BASE_Z_M = 0.8
TOOL_LENGTH_M = 0.05

GANTRY_URDF = """<?xml version="1.0"?>
<robot name="test_gantry">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="carriage_x"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01"
    izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="carriage_y"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01"
    izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool0">
    <inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0"
      ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.02" length="0.04"/>
      </geometry></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.02" length="0.04"/>
      </geometry></collision>
  </link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="carriage_x"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1000" velocity="2"/></joint>
  <joint name="y" type="prismatic"><parent link="carriage_x"/><child link="carriage_y"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1000" velocity="2"/></joint>
  <joint name="z" type="prismatic"><parent link="carriage_y"/><child link="tool0"/>
    <origin rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.8" effort="1000" velocity="2"/></joint>
</robot>
"""


def bin_pose(x_m: float, y_m: float, z_m: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x_m, y_m, z_m)
    return T


def vacuum_model() -> GripperModel:
    flange_T_tcp = np.eye(4)
    flange_T_tcp[2, 3] = TOOL_LENGTH_M
    return GripperModel(name='test_cup', kind=GripperKind.VACUUM, flange_T_tcp=flange_T_tcp,
                        collision=(), opening_min_m=0.0, opening_max_m=0.0, close_time_s=0.1,
                        open_time_s=0.1, cup_radius_m=0.015)


def finger_model() -> GripperModel:
    flange_T_tcp = np.eye(4)
    flange_T_tcp[2, 3] = TOOL_LENGTH_M + 0.04
    return GripperModel(name='test_fingers', kind=GripperKind.FINGER, flange_T_tcp=flange_T_tcp,
                        collision=(), opening_min_m=0.005, opening_max_m=0.085,
                        close_time_s=0.3, open_time_s=0.3, pad_width_m=0.02,
                        pad_length_m=0.05, preshape_margin_m=0.02, tip_clearance_m=0.005)


def make_mount(urdf: Path, gripper: GripperModel | None = None) -> RobotMount:
    base = np.eye(4)
    base[2, 3] = BASE_Z_M
    return RobotMount(urdf_path=urdf, joint_names=('x', 'y', 'z'), conveyor_T_base=base,
                      home=np.array([0.0, 0.0, 0.3]), gripper=gripper or vacuum_model(),
                      tool_link='tool0')


CELL = CellDescription(
    belt_length_m=10.0, belt_width_m=0.6, belt_speed_mps=0.35,
    bins={'stone': bin_pose(0.3, 0.55, -0.1), 'wood': bin_pose(-0.3, 0.55, -0.1)})  # rim centres


def make_world(urdf: Path, config: SimConfig | None = None, seed: int = 7,
               gripper: GripperModel | None = None) -> SimWorld:
    config = config or SimConfig(spawn=SpawnConfig(rate_per_min=0.0))
    return SimWorld(config, make_mount(urdf, gripper), CELL, np.random.default_rng(seed))
