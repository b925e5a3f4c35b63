# 4-axis Cartesian gantry (x, y, z, rotation about z) over the belt: the third robot type of CDW
# sorting, added only through the interface (raapwaste_robots/gantry.py, this file and
# urdf/gantry.urdf). Read by raapwaste_robots.load_robot('gantry').
/**:
  ros__parameters:
    robot:
      name: gantry
      model: 'raapwaste_robots.gantry:GantryModel'
      urdf: gantry.urdf
      flange_link: flange
      joint_names: [gantry_x, gantry_y, gantry_z, gantry_rz]
      limits:
        # Strokes (m): x along the belt +-0.6, y from the far belt edge to beyond the bins,
        # z = column extension down 0..0.8; yaw +-360 deg.
        lower: [-0.6, -0.7, 0.0, -6.283185307179586]
        upper: [0.6, 0.6, 0.8, 6.283185307179586]
        # Toothed-belt axes typical of sorting gantries: 2 / 2.5 / 1.5 m/s, yaw 12 rad/s.
        velocity: [2.0, 2.5, 1.5, 12.0]
        # Planner's choice: 10 m/s^2 (x, y; ~1 g), 8 m/s^2 on z, 60 rad/s^2 yaw; jerk reached
        # in 50 ms.
        acceleration: [10.0, 10.0, 8.0, 60.0]
        jerk: [200.0, 200.0, 160.0, 1200.0]
      # `--motion-profile conservative`: the same limits (they are already the planner's
      # measured choice); named so that every robot takes the same profiles.
      motion_profiles:
        conservative: {}
      joint_weights: [1.0, 1.0, 1.0, 0.1]
      # Bridge zero 1.3 m above the belt, y zero 0.3 m towards the bins: flange z from 0.05
      # to 0.85 m above the belt, y from -1.0 to 0.3 m (belt and bins).
      base: {xyz_m: [0.0, -0.3, 1.3], rpy_rad: [0.0, 0.0, 0.0]}
      home: [0.0, 0.3, 0.55, 0.0]            # vacuum TCP 0.15 m above the belt centre at x = 0
      # The place configurations are the cell's: config/cells/<cell>.yaml.
      tool_offsets:
        vacuum: {xyz_m: [0.0, 0.0, 0.0], rpy_rad: [0.0, 0.0, 0.0]}
        finger: {xyz_m: [0.0, 0.0, 0.0], rpy_rad: [0.0, 0.0, 0.0]}
      kinematics:
        column_m: 0.45             # bridge zero to flange at zero extension
      workspace:
        max_tool_tilt_rad: 0.01    # accepted tilt, solved as straight down (see fourdof.py)
      # Static portal in the base frame: two rails the bridge runs on, four posts.
      stand:
        rail_1: {kind: box, params: [2.4, 0.1, 0.1], xyz_m: [0.0, -0.9, 0.1]}
        rail_2: {kind: box, params: [2.4, 0.1, 0.1], xyz_m: [0.0, 0.8, 0.1]}
        post_1: {kind: box, params: [0.1, 0.1, 2.15], xyz_m: [1.1, -0.9, -1.025]}
        post_2: {kind: box, params: [0.1, 0.1, 2.15], xyz_m: [-1.1, -0.9, -1.025]}
        post_3: {kind: box, params: [0.1, 0.1, 2.15], xyz_m: [1.1, 0.8, -1.025]}
        post_4: {kind: box, params: [0.1, 0.1, 2.15], xyz_m: [-1.1, 0.8, -1.025]}
      ignore_pairs: ['bridge_link:rail_1', 'bridge_link:rail_2']
