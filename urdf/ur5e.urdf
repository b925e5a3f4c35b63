<?xml version="1.0"?>
<!-- UR5e, simplified: link and joint names as in Universal Robots' ur_description; joint
     origins straight from the standard DH parameters (d1 = 0.1625, a2 = -0.425, a3 = -0.3922,
     d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m), so FK of base_link -> tool0 equals the DH FK of
     raapwaste_robots.ur5e (tested against pinocchio to 1e-9). Each link is a cylinder along the
     DH segment it carries (the elbow and shoulder offsets that cancel in DH are not drawn).
     Masses from the issue (UR data: 3.761, 8.058, 2.846, 1.37, 1.3, 0.365 kg); inertias of solid
     cylinders of that mass. base_link is the DH base frame: UR's own description names that
     frame "base" and rotates base_link by pi about z relative to it; here they coincide.
     Limits: +-2*pi on every joint but the elbow (+-pi, as ur_description), 180 deg/s. -->
<robot name="ur5e">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.045" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.008325" ixy="0" ixz="0" iyy="0.008325" iyz="0" izz="0.01125"/></inertial>
    <visual><origin xyz="0 0 0.045" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.09"/></geometry></visual>
    <collision><origin xyz="0 0 0.045" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.09"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0.08125" rpy="0 0 0"/><mass value="3.761"/><inertia ixx="0.0122487" ixy="0" ixz="0" iyy="0.0122487" iyz="0" izz="0.00794511"/></inertial>
    <visual><origin xyz="0 0 0.08125" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.1625"/></geometry></visual>
    <collision><origin xyz="0 0 0.08125" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.1625"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <inertial><origin xyz="-0.2125 0 0" rpy="0 0 0"/><mass value="8.058"/><inertia ixx="0.0121877" ixy="0" ixz="0" iyy="0.127384" iyz="0" izz="0.127384"/></inertial>
    <visual><origin xyz="-0.2125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.055" length="0.425"/></geometry></visual>
    <collision><origin xyz="-0.2125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.055" length="0.425"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <inertial><origin xyz="-0.1961 0 0" rpy="0 0 0"/><mass value="2.846"/><inertia ixx="0.00288157" ixy="0" ixz="0" iyy="0.037922" iyz="0" izz="0.037922"/></inertial>
    <visual><origin xyz="-0.1961 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.045" length="0.3922"/></geometry></visual>
    <collision><origin xyz="-0.1961 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.045" length="0.3922"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0 0.06665" rpy="0 0 0"/><mass value="1.37"/><inertia ixx="0.00257661" ixy="0" ixz="0" iyy="0.00257661" iyz="0" izz="0.001096"/></inertial>
    <visual><origin xyz="0 0 0.06665" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.1333"/></geometry></visual>
    <collision><origin xyz="0 0 0.06665" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.1333"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0.04985" rpy="0 0 0"/><mass value="1.3"/><inertia ixx="0.00159684" ixy="0" ixz="0" iyy="0.00159684" iyz="0" izz="0.00104"/></inertial>
    <visual><origin xyz="0 0 0.04985" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0997"/></geometry></visual>
    <collision><origin xyz="0 0 0.04985" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0997"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0 0.0498" rpy="0 0 0"/><mass value="0.365"/><inertia ixx="0.000447738" ixy="0" ixz="0" iyy="0.000447738" iyz="0" izz="0.000292"/></inertial>
    <visual><origin xyz="0 0 0.0498" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0996"/></geometry></visual>
    <collision><origin xyz="0 0 0.0498" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0996"/></geometry></collision>
  </link>
  <link name="flange"/>
  <link name="tool0"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <!-- ROS-Industrial flange (x out of the tool plate) and tool0 (z out), as ur_description. -->
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/><child link="flange"/>
    <origin xyz="0 0 0.0996" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/><child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
</robot>
