# The delta's own cell (the trial's default for --robot delta): three chutes in a row beside the
# belt on the bins' side, 2 cm off its edge, centred on the robot's axis, inside its working
# cylinder; the piece is released 0.25 m over the rim (the shared cell's 0.4 m was for the
# joint-space approach from bins 0.5 to 0.85 m off the belt centre). bench_cycle: 1.08 s mean
# cycle against 1.18 s at 0.4 m and 1.28 s in the shared cell.
# Conveyor frame (the world frame) and every other part as in config/cells/shared.yaml.
/**:
  ros__parameters:
    cell:
      belt:
        x_min_m: -5.0          # the belt runs x in [-5, 5]
        length_m: 10.0
        width_m: 0.6           # a common CDW sorting belt; y in [-0.3, 0.3]
        thickness_m: 0.05      # collision slab below the top surface
        speed_mps: 0.35
      # Open-top chutes beside the belt on the -y side, 2 cm off its edge, 0.32 m apart; 0.3 m
      # square. Pose = centre of the rim, z up; size = outer x, y, depth.
      bins:
        bin_stone: {xyz_m: [-0.32, -0.47, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
        bin_wood: {xyz_m: [0.0, -0.47, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
        bin_plastic: {xyz_m: [0.32, -0.47, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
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
      # TCP 0.25 m over each rim centre, wrist 0 (python -m raapwaste_robots.cell_check --robot
      # delta --cell delta --height-above-rim-m 0.25).
      place_configurations:
        delta:
          bin_stone: [0.7663, 0.4546, -0.0288, 0.0]
          bin_wood: [0.3307, 0.5522, 0.0899, 0.0]
          bin_plastic: [0.0102, 0.7947, 0.3803, 0.0]
