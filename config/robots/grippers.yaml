# Grippers, independent of the robot they are mounted on. Each robot's YAML gives the adapter
# from its flange to the gripper's mount (robot.tool_offsets.<gripper>); the TCP below is
# relative to that mount, z out of the tool. Collision primitives are in the TCP frame; the
# first one (named 'gripper') is the tip that may touch the belt during a grasp.
/**:
  ros__parameters:
    grippers:
      vacuum:
        kind: vacuum
        tcp: {xyz_m: [0.0, 0.0, 0.15], rpy_rad: [0.0, 0.0, 0.0]}  # cup lip 150 mm out
        cup_radius_m: 0.02                  # 40 mm bellows cup, for 25-150 mm pieces
        opening_min_m: 0.0                  # a cup does not open
        opening_max_m: 0.0
        close_time_s: 0.12                  # vacuum build-up to grip pressure
        open_time_s: 0.08                   # blow-off release
        grip_pressure_pa: -60000.0          # target of a grasp, relative to ambient
        collision:
          tip: {kind: cylinder, params: [0.025, 0.06], xyz_m: [0.0, 0.0, -0.03]}
          body: {kind: cylinder, params: [0.035, 0.09], xyz_m: [0.0, 0.0, -0.105]}
      # The one source of the finger gripper's geometry: the grasp generator (largest width,
      # opening, grasp height), the scheduler (closing time inside the tracking, release
      # dwell) and the sim (the pads that squeeze a piece) all read it from here. The fingers
      # close along the TCP's x axis; the grasp generator turns that axis across a piece's
      # shorter side.
      finger:
        kind: finger
        tcp: {xyz_m: [0.0, 0.0, 0.17], rpy_rad: [0.0, 0.0, 0.0]}  # between the fingertips
        opening_min_m: 0.0
        opening_max_m: 0.16                 # stroke covers the 150 mm largest piece
        close_time_s: 0.35                  # full stroke at the gripper's rated speed
        open_time_s: 0.35
        pad_width_m: 0.02                   # pad across the closing axis (TCP y)
        pad_length_m: 0.05                  # pad from the fingertip up (TCP -z)
        # Pre-shape to the piece's width plus this, both sides together: 10 mm a side takes
        # the grasp pose's error (the sim's pieces drift up to 4 mm on the belt) and closes
        # in 0.02 / 0.16 x 0.35 = 44 ms, inside the 0.15 s tracking.
        preshape_margin_m: 0.02
        tip_clearance_m: 0.005              # fingertips at least this far above the belt top
        collision:
          fingers: {kind: box, params: [0.2, 0.04, 0.07], xyz_m: [0.0, 0.0, -0.035]}
          body: {kind: box, params: [0.2, 0.08, 0.1], xyz_m: [0.0, 0.0, -0.12]}
