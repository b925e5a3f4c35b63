# Universal Robots UR5e, 6-DOF, beside the belt on the -y side, facing the belt.
# Read by raapwaste_robots.load_robot('ur5e'); the kinematics are raapwaste_robots/ur5e.py.
/**:
  ros__parameters:
    robot:
      name: ur5e
      model: 'raapwaste_robots.ur5e:UR5eModel'
      urdf: ur5e.urdf
      flange_link: tool0            # URDF link = DH frame 6, the flange the tool offsets start at
      joint_names: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint,
                    wrist_2_joint, wrist_3_joint]
      limits:
        # Position (rad): UR5e data sheet +-360 deg; the elbow is held to +-180 deg as in UR's
        # own ur_description (the forearm would hit the upper arm beyond it).
        lower: [-6.283185307179586, -6.283185307179586, -3.141592653589793, -6.283185307179586,
                -6.283185307179586, -6.283185307179586]
        upper: [6.283185307179586, 6.283185307179586, 3.141592653589793, 6.283185307179586,
                6.283185307179586, 6.283185307179586]
        # Velocity (rad/s): 180 deg/s on every joint (UR5e data sheet).
        velocity: [3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793,
                   3.141592653589793, 3.141592653589793]
        # UR publishes no joint acceleration or jerk limits; these are the planner's choice.
        # Acceleration (rad/s^2): 10 on the size-3 joints (base, shoulder, elbow; full speed in
        # 0.31 s), 8 on the wrists (0.39 s). The shoulder's ~150 N m peak torque over the arm's
        # ~5 kg m^2 inertia at full reach with 5 kg payload allows ~30 rad/s^2: 10 keeps a
        # margin of 3 for tracking and payload swing. The held piece then sees, at the cup
        # 0.6 m from the base axis, 10 x 0.6 = 6 m/s^2 tangential while the base speeds up and
        # pi^2 x 0.6 = 5.9 m/s^2 centripetal at full base speed: 6 to 8.5 m/s^2 (0.6 to 0.87 g)
        # lateral, which a 1.5 kg piece on a 40 mm cup at -60 kPa holds (75 N of suction,
        # about 0.5 x 75 = 37 N of friction against the 13 N of 1.5 kg x 8.5 m/s^2).
        acceleration: [10.0, 10.0, 10.0, 8.0, 8.0, 8.0]
        # Jerk (rad/s^3): acceleration reached in 0.1 s, which keeps the suction cup's
        # lateral load smooth and excites no visible vibration on a pedestal mount.
        jerk: [100.0, 100.0, 100.0, 80.0, 80.0, 80.0]
      # `--motion-profile conservative`: the limits before the per-robot cells (5 rad/s^2 on
      # the size-3 joints, a margin > 5 to the torque limit; as UR's own ur_moveit_config), for
      # like-for-like comparisons with earlier figures.
      motion_profiles:
        conservative:
          acceleration: [5.0, 5.0, 5.0, 8.0, 8.0, 8.0]
          jerk: [50.0, 50.0, 50.0, 80.0, 80.0, 80.0]
      # Weights of the joint distance used by nearest_ik: big joints move more mass.
      joint_weights: [2.0, 2.0, 1.5, 1.0, 1.0, 0.5]
      # conveyor_T_base: on a pedestal 0.45 m beside the belt centre, base -x facing the belt
      # (+y; a UR arm reaches along its base -x at zero pan), base plate at belt height.
      # Reaches the belt centre line, the far belt edge (0.75 m) and every bin of config/cells/shared.yaml.
      base: {xyz_m: [0.0, -0.45, 0.0], rpy_rad: [0.0, 0.0, -1.5707963267948966]}
      # Home: tool pointing down 0.35 m above the belt centre line at x = 0 (nearest_ik from
      # the classic [0, -pi/2, pi/2, -pi/2, -pi/2, 0]), rounded to 1e-4 rad.
      home: [-0.3007, -1.7166, 1.6742, -1.5284, -1.5708, -0.3007]
      # Adapter between the flange (tool0) and each gripper's mount (ISO 9409-1-50-4-M6).
      # The place configurations are the cell's: config/cells/<cell>.yaml.
      tool_offsets:
        vacuum: {xyz_m: [0.0, 0.0, 0.0], rpy_rad: [0.0, 0.0, 0.0]}
        finger: {xyz_m: [0.0, 0.0, 0.0], rpy_rad: [0.0, 0.0, 0.0]}
      kinematics:
        # Standard DH, Universal Robots' published values; alpha = (pi/2, 0, 0, pi/2, -pi/2, 0).
        d1_m: 0.1625
        a2_m: -0.425
        a3_m: -0.3922
        d4_m: 0.1333
        d5_m: 0.0997
        d6_m: 0.0996
      workspace:
        reach_m: 0.85              # data sheet reach, about the shoulder, of the wrist centre
        max_tool_tilt_rad: 0.35    # scheduler's cone about straight down (20 deg)
        tcp_z_min_m: -0.6          # floor of the bins
      # Static stand in the base frame.
      stand:
        pedestal: {kind: cylinder, params: [0.1, 0.8], xyz_m: [0.0, 0.0, -0.4]}
      ignore_pairs: ['base_link:pedestal', 'shoulder_link:pedestal']
