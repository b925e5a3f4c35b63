# The gantry's own cell (the trial's default for --robot gantry): three chutes in a row beside
# the belt, 2 cm off its edge, under the bridge's y stroke; the piece is released 0.2 m over the
# rim. bench_cycle: 1.78 s mean cycle against 1.98 s in the shared cell (its plastic bin
# 0.85 m off the belt centre).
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
      # TCP 0.2 m over each rim centre (python -m raapwaste_robots.cell_check --robot gantry
      # --cell gantry --height-above-rim-m 0.2).
      place_configurations:
        gantry:
          bin_stone: [-0.32, -0.17, 0.6, 0.0]
          bin_wood: [0.0, -0.17, 0.6, 0.0]
          bin_plastic: [0.32, -0.17, 0.6, 0.0]
