# The UR5e's own cell (the trial's default for --robot ur5e): chutes on the robot's side of the
# belt, right at its edge and either side of the pedestal, where the arm reaches them from the
# pick zone with the least base rotation its pedestal allows (bench_cycle: largest base turn of a
# transfer). Chosen by measurement (bench_cycle, stone pieces from each chute): stone upstream
# beside the pedestal (x = -0.3), wood downstream (x = +0.3), plastic further upstream
# (x = -0.62): 3.14 s mean cycle (10 rad/s^2, no blending) against 3.20 s with stone and wood
# both upstream; the cycle from the shared cell's bins (one behind the base, 160 deg of pan) at
# the same limits is 3.25 s.
# Closer to the belt than 2 cm the chute touches the belt frame; closer to the pedestal than
# 5 cm, the pedestal (raapwaste_robots.cell_check).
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
      # Open-top chutes beside the belt on the -y side, 2 cm off its edge; 0.3 m square (0.28 m
      # opening for the 150 mm piece), rim 0.1 m below the belt top. Pose = centre of the rim,
      # z up; size = outer x, y, depth.
      bins:
        bin_stone: {xyz_m: [-0.3, -0.47, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
        bin_wood: {xyz_m: [0.3, -0.47, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
        bin_plastic: {xyz_m: [-0.62, -0.47, -0.1], size_m: [0.3, 0.3, 0.4], wall_m: 0.01}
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
      # Tool down, TCP 0.3 m over each rim centre (raapwaste_robots.cell_check prints them:
      # python -m raapwaste_robots.cell_check --robot ur5e --cell ur5e --height-above-rim-m 0.3).
      place_configurations:
        ur5e:
          bin_stone: [1.178, -2.0989, 2.3043, -1.7762, -1.5708, 1.178]
          bin_wood: [-2.0967, -2.0989, 2.3043, -1.7762, -1.5708, -2.0967]
          bin_plastic: [1.3865, -1.2555, 1.5583, -1.8736, -1.5708, 1.3865]
