<?xml version="1.0"?>
<!-- FANUC M-3iA/6S delta: OPEN-CHAIN STAND-IN for display and the simulator only.
     The parallel mechanism cannot be a URDF tree; its kinematics live in
     raapwaste_robots/delta.py. This chain places the platform: prismatic delta_x, delta_y,
     delta_z (platform centre in the base frame, base z up) and the revolute wrist delta_wrist.
     Drive it with DeltaModel.stand_in_joint_positions(q), which maps the delta joint vector
     (3 arm angles + wrist) to these four joints. The arms themselves are only in the model's
     collision_shapes(q) (capsules), which a simulator may draw as debug geometry. -->
<robot name="delta">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="120.0"/>
      <inertia ixx="3.0" ixy="0" ixz="0" iyy="3.0" iyz="0" izz="5.0"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.3" length="0.1"/></geometry></visual>
  </link>
  <link name="delta_x_link">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="delta_y_link">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="platform_link">
    <inertial><mass value="1.0"/><inertia ixx="2e-3" ixy="0" ixz="0" iyy="2e-3" iyz="0" izz="3e-3"/></inertial>
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.09" length="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.09" length="0.05"/></geometry></collision>
  </link>
  <link name="wrist_link">
    <inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <link name="flange"/>
  <joint name="delta_x" type="prismatic">
    <parent link="base_link"/><child link="delta_x_link"/><axis xyz="1 0 0"/>
    <limit lower="-0.7" upper="0.7" effort="1000" velocity="10"/>
  </joint>
  <joint name="delta_y" type="prismatic">
    <parent link="delta_x_link"/><child link="delta_y_link"/><axis xyz="0 1 0"/>
    <limit lower="-0.7" upper="0.7" effort="1000" velocity="10"/>
  </joint>
  <joint name="delta_z" type="prismatic">
    <parent link="delta_y_link"/><child link="platform_link"/><axis xyz="0 0 1"/>
    <limit lower="-1.4" upper="-0.6" effort="1000" velocity="10"/>
  </joint>
  <joint name="delta_wrist" type="revolute">
    <parent link="platform_link"/><child link="wrist_link"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="34.9"/>
  </joint>
  <!-- The flange faces down: z of the tool along -z of the base. -->
  <joint name="wrist-flange" type="fixed">
    <parent link="wrist_link"/><child link="flange"/>
    <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
  </joint>
</robot>
