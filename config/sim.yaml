# raapwaste-sim: the pybullet sorting cell (raapwaste_sim.node.SimNode).
# Every name is declared, with description and range, in raapwaste_sim.settings.SIM_PARAMS.
# Units SI (m, s, rad, Pa) unless the name says px. The belt geometry, bins and frames come from
# the cell (config/cells/<cell>.yaml, parameter cell), the robot from config/robots/<robot>.yaml.
raapwaste_sim:
  ros__parameters:
    robot: ur5e                       # config/robots/<robot>.yaml
    gripper: vacuum                   # vacuum | finger
    config_dir: ''                    # '' = the repository's config/
    cell: shared                      # config/cells/<cell>.yaml (a trial sets the robot's own)
    motion_profile: default           # default | conservative (config/robots/<robot>.yaml)
    seed: 1                           # one seed, one reproducible trial
    real_time_factor: 1.0             # sim s per wall s; 0 = as fast as possible (open loop only)
    placement_rate_per_min: 20.0      # PR, Poisson arrivals
    line.station_spacing_m: 2.0       # a line of robots (--robot delta,ur5e): each one this far downstream of the one before
    belt.speed_mps: 0.35
    spawn.x_m: -2.0                   # placement line, 0.8 m upstream of the camera centre
    spawn.lateral_sigma_m: 0.08       # lateral position ~ N(0, sigma), clipped to +-limit
    spawn.lateral_limit_m: 0.22
    spawn.size_min_m: 0.025           # largest dimension of a piece in [min, max]
    spawn.size_max_m: 0.15
    spawn.shape_bank_size: 256        # the first pieces' shapes, reused by later ones (bounded memory)
    spawn.material_probs: [0.3333333333, 0.3333333333, 0.3333333334]  # stone, wood, plastic
    camera.enabled: true              # false: no images (e.g. trials with ground_truth detections)
    camera.rate_hz: 5.0               # frames per sim second; a frame costs ~0.1 s of wall time
    camera.x_m: -1.2                  # optical centre, looking straight down
    camera.y_m: 0.0
    camera.z_m: 1.0
    camera.yaw_rad: -1.5707963267948966  # image top = downstream (+x), image right = -y
    camera.width_px: 640
    camera.height_px: 480
    camera.horizontal_fov_rad: 0.9036269198  # 40 deg vertical at 640x480
    detector: perception              # ground_truth: this node publishes /raapwaste/detections
    ground_truth_detections: false    # true: ground-truth detections whatever the detector
    ground_truth.rate_hz: 5.0
    # /clock, /joint_states and /gripper/state per sim second. Until the rate schedule
    # (raapwaste_sim.rates) kept a rate between the 240 Hz steps, 100 Hz ran at 80 and 50 at
    # 48; the graph was tuned at those. At 100/100/50 the delta's 45 s graph trial at
    # real-time factor 2 (tests/raapwaste_launch/test_trial_graph.py) went late on 2 cores:
    # its first way home TIMED_OUT and a held piece read as a missed grasp.
    clock.rate_hz: 80.0
    joint_states.rate_hz: 80.0
    gripper_state.rate_hz: 48.0
    # Lock-step pacing (raapwaste_sim.pacing): the launch description names the paced nodes.
    pace.nodes: ['']                      # none (ROS 2 cannot type an empty list): unpaced
    pace.max_lag_s: 0.2                   # sim s the clock may run ahead of the slowest one
    pace.silence_timeout_s: 10.0          # wall s; then the trial is not valid
    drive.servo_lag_s: 0.01               # position loop with velocity feed-forward
    drive.velocity_limit_factor: 1.0      # x the robot model's (data sheet) velocity limits
    drive.acceleration_limit_factor: 3.0  # x the model's (planner's) acceleration limits
    # The trajectory controller: JTC's (Jazzy) parameters, Jazzy's defaults unless set here.
    # The project departs in two named settings (README, "The controller"), and
    # config/ros2_control/joint_trajectory_controller.yaml does the same on hardware.
    controller.path_position_tolerance: 0.05     # rad or m; a plan the drive cannot follow aborts
    controller.goal_position_tolerance: 0.01     # rad or m
    controller.stopped_velocity_tolerance: 0.01  # rad/s or m/s (Jazzy's default)
    controller.goal_time_tolerance_s: 0.5
    controller.allow_nonzero_velocity_at_trajectory_end: true  # departure: tracking ends at belt speed
    controller.splice_at_start_time: true  # departure: a segment sent ahead takes over at its stamp
    disturbance.offset: [0.2]         # /raapwaste/sim/push: joint offsets (missing joints: 0)
    disturbance.duration_s: 0.5
    gripper.vacuum_centre_tolerance_m: 0.02   # cup and object centres this close (xy) to attach
    gripper.contact_margin_m: 0.006           # TCP this close to the surface counts as touching
