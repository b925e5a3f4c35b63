# The UR5e's own cell (the trial's default for --robot ur5e): three chutes on the robot's side of
# the belt, 2 cm off its edge, in a row upstream of the pedestal, where the pieces arrive and
# the SPT rule picks them: a transfer from an upstream pick turns the base at most ~50 deg
# (bench_cycle's largest base turn; the shared cell's bin behind the base takes 171 deg).
# Measured (bench_cycle, default profile): 2.67 s mean cycle, against 2.85 s with chutes either
# side of the pedestal (x = -0.3 / +0.3 / -0.62: up to 178 deg, as a chute beside the base
# downstream lies at pan -2.1 rad) and 3.74 s in the shared cell with the conservative profile.
# Chutes 0.21 m along the belt, 0.225 m apart: the 150 mm piece fits their 0.19 m opening with
# 2 cm each side (raapwaste_robots.cell_check); the one nearest the pedestal clears it by 4.5 cm.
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
      # Open-top chutes beside the belt on the -y side, 0.3 m across (2 cm off the belt's edge),
      # 0.21 m along it, rim 0.1 m below the belt top. Pose = centre of the rim, z up; size =
      # outer x, y, depth.
      bins:
        bin_stone: {xyz_m: [-0.25, -0.47, -0.1], size_m: [0.21, 0.3, 0.4], wall_m: 0.01}
        bin_wood: {xyz_m: [-0.475, -0.47, -0.1], size_m: [0.21, 0.3, 0.4], wall_m: 0.01}
        bin_plastic: {xyz_m: [-0.7, -0.47, -0.1], size_m: [0.21, 0.3, 0.4], wall_m: 0.01}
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
          bin_stone: [1.0903, -2.2836, 2.3715, -1.6587, -1.5708, 1.0903]
          bin_wood: [1.3287, -1.5956, 1.9546, -1.9297, -1.5708, 1.3287]
          bin_plastic: [1.4078, -1.0676, 1.2866, -1.7898, -1.5708, 1.4078]
