# raapwaste-scheduler: queue Q, projection, pick and place pipelines, scheduling rules.
# Read by raapwaste_scheduler.config.SchedulerConfig (ranges there); SI units in the names.
raapwaste_scheduler:
  ros__parameters:
    # fifo | lifo | spt | sspt | lpt | sd | ld | slack | lookahead (changeable at run time)
    rule: spt
    belt_speed_mps: 0.35          # conveyor speed along +x of the conveyor frame
    # Horizon: contact 0.6 .. 5.2 s after the start time. An object seen by the camera
    # (x = -1.2 m) reaches the robots' upstream reach (x = -0.5 .. -0.8 m) 1.2 .. 3.2 s later
    # at 0.35 m/s, and the UR5e's approach from a bin takes up to 1.5 s: a 1 s horizon
    # (k = 10 x 0.1 s) found no plan for an object just detected.
    projection_count: 24          # k projections per grasp
    projection_step_s: 0.2        # between projections (on a global grid of this step)
    min_lead_s: 0.6               # first contact at least this long after the start (>= descent)
    max_age_s: 20.0               # prune candidates detected longer ago
    downstream_margin_m: 0.0      # prune once past the workspace's downstream end + this
    approach_height_m: 0.05       # the descent starts this high above the grasp
    descent_duration_s: 0.45      # descent onto the moving object (per robot: config/scheduler/)
    descent_blend_fraction: 0.0   # share of the descent the approach takes over (profiles/)
    tracking_duration_s: 0.15     # tracking at grasp height while the gripper closes (>= close time)
    retreat_height_m: 0.08        # lift after the grasp
    retreat_duration_s: 0.5       # (per robot: config/scheduler/<robot>.yaml)
    # Release at the bin's place configuration (TCP 0.2 m above the rim): the piece drops
    # into the open bin, as into a sorting chute. Descending 5 cm first (and lifting back)
    # cost the UR5e 0.94 s of a 4.8 s cycle and placed nothing better.
    place_drop_height_m: 0.0      # release this far below the bin's place configuration
    place_descent_duration_s: 0.25  # (when > 0) slowed down automatically when the limits need
    release_duration_s: 0.1       # dwell while the gripper opens (>= open time)
    place_retreat: true
    # Release while the transfer still moves, as early as the piece's fall still lands whole
    # in the bin (config/scheduler/profiles/ turns it on per motion profile), the piece let go
    # up to this much earlier or later than planned (the sim's 240 Hz step is 4 ms).
    release_in_passing: false
    release_timing_tolerance_s: 0.01
    cartesian_dt_s: 0.02          # sampling of every trajectory
    collision_dt_s: 0.05          # collision checks at most this far apart along a motion
    planner: rrtconnect           # OMPL fallback of the pre-place motion: rrtconnect | rrtstar | bitstar | prm
    planner_time_limit_s: 0.2
    parallel: serial              # serial | threads (threads ~= serial here: GIL-bound)
    workers: 2
    # The rules that look past the next pick (docs/SCHEDULING.md): lookahead plans H picks
    # ahead, keeping `beam` sequences at each step; both assume the tree's pause between plans
    # (handover_margin_s, in config/common.yaml).
    lookahead_horizon: 3
    lookahead_beam: 2
    materials: [stone, wood, plastic]
    bins: [bin_stone, bin_wood, bin_plastic]
