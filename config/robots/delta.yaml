# FANUC M-3iA/6S, 4-axis delta, hanging from a frame over the belt.
# Read by raapwaste_robots.load_robot('delta'); kinematics in raapwaste_robots/delta.py.
/**:
  ros__parameters:
    robot:
      name: delta
      model: 'raapwaste_robots.delta:DeltaModel'
      urdf: delta.urdf             # open-chain stand-in; see stand_in_joint_positions()
      flange_link: flange
      joint_names: [delta_arm_1, delta_arm_2, delta_arm_3, delta_wrist]
      limits:
        # Arm angles (rad, 0 = upper arm horizontal, + = down): -34..92 deg, the range the
        # envelope design below assumes. Wrist: +-360 deg (an M-3iA J4 turns endlessly in
        # software; two turns keep the cable from winding).
        lower: [-0.6, -0.6, -0.6, -6.283185307179586]
        upper: [1.6, 1.6, 1.6, 6.283185307179586]
        # Velocity (rad/s): FANUC gives only a cycle time (0.3 s for the 25/305/25 mm pick
        # cycle at 1 kg); 6 rad/s on the arms (a 0.6 m arm moves its tip at 3.6 m/s, ~ the
        # M-3iA's 4 m/s class) and 2000 deg/s = 34.9 rad/s on the wrist (data sheet J4).
        velocity: [6.0, 6.0, 6.0, 34.9]
        # Acceleration (rad/s^2) and jerk (rad/s^3): planner's choice, none published.
        # 60 rad/s^2 = 36 m/s^2 at the elbow, which with 1 kg meets the 0.3 s reference cycle
        # in simulation; jerk 1500 rad/s^3 reaches it in 40 ms. Wrist 150 / 5000.
        acceleration: [60.0, 60.0, 60.0, 150.0]
        jerk: [1500.0, 1500.0, 1500.0, 5000.0]
      # `--motion-profile conservative`: the same limits (they are already the planner's
      # measured choice); named so that every robot takes the same profiles.
      motion_profiles:
        conservative: {}
      joint_weights: [1.0, 1.0, 1.0, 0.2]
      # conveyor_T_base: base plate centre 1.29 m above the belt, shifted 0.25 m towards the
      # bins (-y) so that the working cylinder (radius 0.675 m) covers the whole belt width
      # (far edge corners at 0.62 m) and all three bins of config/cells/shared.yaml. The cylinder's
      # top is 0.79 m below the base: flange z from 0.0 to 0.5 m above the belt.
      base: {xyz_m: [0.0, -0.25, 1.29], rpy_rad: [0.0, 0.0, 0.0]}
      # Home: vacuum TCP 0.3 m over the belt centre line at x = 0, wrist 0 (ik, rounded 1e-4).
      home: [0.1333, -0.1918, 0.4331, 0.0]
      # The place configurations are the cell's: config/cells/<cell>.yaml.
      tool_offsets:
        vacuum: {xyz_m: [0.0, 0.0, 0.0], rpy_rad: [0.0, 0.0, 0.0]}
        finger: {xyz_m: [0.0, 0.0, 0.0], rpy_rad: [0.0, 0.0, 0.0]}
      kinematics:
        # Not published by FANUC: chosen so the envelope contains the data sheet's working
        # range (diameter 1350 mm x 500 mm high) with 15 mm radial margin, by a grid search
        # over L and l (shortest L + l wins) with the limits above and the transmission bound
        # below. Source of the range: FANUC M-3iA/6S data sheet. Only R - r matters in the
        # kinematics; R and r follow the M-3iA's visible base and platform proportions.
        base_radius_m: 0.23        # R: shoulder axes from the base centre
        platform_radius_m: 0.07    # r: ball-joint pairs from the platform centre
        upper_arm_m: 0.60          # L
        lower_arm_m: 1.10          # l (parallelogram rods)
        min_transmission_sin: 0.25 # |sin| of upper/lower arm angle; below = near singular
        arm_collision_radius_m: 0.04
      workspace:
        # The stated working range, in the base frame (z up): cylinder axis = base z axis.
        radius_m: 0.675
        z_top_m: -0.79
        height_m: 0.5
        max_tool_tilt_rad: 0.01    # accepted tilt, solved as straight down (see fourdof.py)
      # Static frame in the base frame: four posts outside the belt and the bins, and a top.
      stand:
        post_1: {kind: cylinder, params: [0.05, 2.6], xyz_m: [0.9, 0.75, -0.79]}
        post_2: {kind: cylinder, params: [0.05, 2.6], xyz_m: [-0.9, 0.75, -0.79]}
        post_3: {kind: cylinder, params: [0.05, 2.6], xyz_m: [0.9, -0.75, -0.79]}
        post_4: {kind: cylinder, params: [0.05, 2.6], xyz_m: [-0.9, -0.75, -0.79]}
        top: {kind: box, params: [1.9, 1.6, 0.05], xyz_m: [0.0, 0.0, 0.5]}
