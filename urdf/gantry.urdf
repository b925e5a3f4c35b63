<?xml version="1.0"?>
<!-- 4-axis Cartesian gantry over the belt: bridge (gantry_x), carriage (gantry_y), telescoping
     column (gantry_z, extension DOWN), tool yaw (gantry_rz). Base frame z up at the bridge's
     zero position; the flange faces down at (x, y, -z - 0.45). The rails and posts are static
     (config/robots/gantry.yaml, robot.stand). Kinematics: raapwaste_robots/gantry.py. -->
<robot name="gantry">
  <link name="base_link">
    <inertial><mass value="50.0"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="bridge_link">
    <inertial><origin xyz="0 -0.05 0.1"/><mass value="25.0"/><inertia ixx="5.4" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="5.4"/></inertial>
    <visual><origin xyz="0 -0.05 0.1"/><geometry><box size="0.12 1.6 0.12"/></geometry></visual>
    <collision><origin xyz="0 -0.05 0.1"/><geometry><box size="0.12 1.6 0.12"/></geometry></collision>
  </link>
  <link name="carriage_link">
    <inertial><mass value="6.0"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><box size="0.12 0.2 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.12 0.2 0.2"/></geometry></collision>
  </link>
  <link name="column_link">
    <inertial><mass value="4.0"/><inertia ixx="0.27" ixy="0" ixz="0" iyy="0.27" iyz="0" izz="0.004"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.08 0.08 0.9"/></geometry></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.08 0.08 0.9"/></geometry></collision>
  </link>
  <link name="wrist_link">
    <inertial><mass value="0.8"/><inertia ixx="6e-4" ixy="0" ixz="0" iyy="6e-4" iyz="0" izz="1e-3"/></inertial>
    <visual><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.05" length="0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.05" length="0.06"/></geometry></collision>
  </link>
  <link name="flange"/>
  <joint name="gantry_x" type="prismatic">
    <parent link="base_link"/><child link="bridge_link"/><axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="2000" velocity="2.0"/>
  </joint>
  <joint name="gantry_y" type="prismatic">
    <parent link="bridge_link"/><child link="carriage_link"/><axis xyz="0 1 0"/>
    <limit lower="-0.7" upper="0.6" effort="1000" velocity="2.5"/>
  </joint>
  <joint name="gantry_z" type="prismatic">
    <parent link="carriage_link"/><child link="column_link"/><axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.8" effort="500" velocity="1.5"/>
  </joint>
  <joint name="gantry_rz" type="revolute">
    <parent link="column_link"/><child link="wrist_link"/><axis xyz="0 0 1"/>
    <origin xyz="0 0 -0.45"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="20" velocity="12.0"/>
  </joint>
  <joint name="wrist-flange" type="fixed">
    <parent link="wrist_link"/><child link="flange"/>
    <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
  </joint>
</robot>
