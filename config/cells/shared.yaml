# The shared sorting cell (`--cell shared`): one layout every robot of config/robots/ reaches,
# for like-for-like comparisons of robots and the paper-like set-up. Each robot also has a cell
# designed around it (config/cells/<robot>.yaml), the trial's default.
# Conveyor frame (the world frame): x along the belt in the direction of travel, z up, belt top
# at z = 0, y = 0 on the belt centre line. Units SI.
# Read by raapwaste_robots.load_cell(name='shared'); a ROS parameter file so nodes can load it.
# The robot's own stand / frame is in its robot YAML (config/robots/<name>.yaml), and the
# robot's base pose too.
/**:
  ros__parameters:
    cell:
      belt:
        x_min_m: -5.0          # the belt runs x in [-5, 5]
        length_m: 10.0
        width_m: 0.6           # a common CDW sorting belt; y in [-0.3, 0.3]
        thickness_m: 0.05      # collision slab below the top surface
        speed_mps: 0.35
      # Open-top bins beside the belt on the -y side (the UR5e's side), within reach of every
      # robot of config/robots/. Pose = centre of the rim, z up; size = outer x, y, depth.
      bins:
        bin_stone: {xyz_m: [-0.4, -0.5, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
        bin_wood: {xyz_m: [0.4, -0.5, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
        bin_plastic: {xyz_m: [0.0, -0.85, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
      material_bins:
        stone: bin_stone
        wood: bin_wood
        plastic: bin_plastic
      # Other fixed geometry (collision primitives; kind box/cylinder/capsule/sphere, params
      # as raapwaste_robots.model.ShapeKind, pose of the primitive's centre).
      static:
        belt_frame: {kind: box, params: [10.0, 0.6, 0.7], xyz_m: [0.0, 0.0, -0.4]}
      # Placeholder for the simulator engineer: camera upstream of the robot, looking straight
      # down. Pose of the optical frame (z = view axis, x right / y down in the image): rpy
      # [pi, 0, pi/2] gives image-right = conveyor +y, image-down = conveyor +x, so objects
      # travel down the image.
      camera:
        xyz_m: [-1.2, 0.0, 1.0]
        rpy_rad: [3.141592653589793, 0.0, 1.5707963267948966]
        horizontal_fov_rad: 0.8   # about 0.85 m of belt at 1 m height: the full 0.6 m width
        width_px: 640
        height_px: 480
      # Per robot, the joint configuration above each bin (raapwaste_robots.load_robot(cell=...)).
      place_configurations:
        # Tool down, TCP 0.4 m above the rim centre (vacuum), the elbow-up, wrist-down branch of
        # home (bin_plastic lies behind the base: pan ~ +160 deg). The piece is released there:
        # a 150 mm piece under the cup clears the rim by 0.25 m, and a transfer between the belt
        # and a bin at this height bends the arm less than 0.2 m above the rim (cycle 0.2 s
        # shorter, measured).
        ur5e:
          bin_stone: [1.3581, -1.8345, 1.8937, -1.63, -1.5708, 1.3581]
          bin_wood: [-2.0322, -1.8345, 1.8937, -1.63, -1.5708, -2.0322]
          bin_plastic: [2.8018, -1.8427, 1.8995, -1.6277, -1.5708, 2.8018]
        # TCP 0.4 m above each bin's rim centre (vacuum), wrist 0; the piece is released there.
        # 0.2 m above the rim, the joint-space approach from a bin to the belt swept the cup
        # through the belt's edge for a third of the grasps (measured); from 0.4 m, 1 in 20.
        delta:
          bin_stone: [0.7804, 0.3131, -0.3244, 0.0]
          bin_wood: [-0.3015, 0.7966, 0.2656, 0.0]
          bin_plastic: [0.4255, 0.9998, -0.3361, 0.0]
        # TCP 0.2 m above each bin's rim centre.
        gantry:
          bin_stone: [-0.4, -0.2, 0.6, 0.0]
          bin_wood: [0.4, -0.2, 0.6, 0.0]
          bin_plastic: [0.0, -0.55, 0.6, 0.0]
