# The default sorting trial: the whole RaapWaste graph, one process per node.
# `raapwaste run` fills the settings from its options; `raapwaste launch` takes --set name=value.
name: sorting_trial
settings:
  robot: ur5e                   # ur5e | delta | gantry; a line along the belt joins several,
                                # upstream first (delta,ur5e): one stack per robot
  station_spacing_m: 2.0        # in a line, how far downstream of the one before each robot
                                # stands (with its cell), m
  cell: ${robot}                # the cell designed for the robot (config/cells/); shared: the one
                                # cell every robot reaches
  motion_profile: default       # default | conservative (config/robots/<robot>.yaml)
  gripper: vacuum               # vacuum | finger
  rule: spt                     # fifo | spt | lifo | sspt | lpt | sd | ld | slack | lookahead
  placement_rate_per_min: 20.0  # Poisson arrivals on the belt, objects/min
  duration_s: 600.0             # trial length, sim seconds
  seed: 1
  real_time_factor: 1.0         # finite: the closed loop keeps up to ~2 on a loaded 2-core box
  detector: ground_truth        # ground_truth | perception
  camera_enabled: false         # render camera images (needed by perception; ~90 ms a frame)
  report_dir: runs/latest
  progress_period_s: 60.0       # sim s between the metrics node's progress lines
  view: false                   # the live view in Foxglove (raapwaste-viewer), ws://127.0.0.1:8765

# A line of robots: each `per_robot` node runs once per robot in /robot<k>, with the robot's
# own values of these settings (one value for all, or one each joined by commas).
line:
  robots: robot
  per_robot: [cell, gripper, motion_profile, rule]
  spacing_m: ${station_spacing_m}

nodes:
  - name: raapwaste_sim
    executable: raapwaste-sim
    params_files: [config/common.yaml, config/sim.yaml]
    parameters:
      robot: ${robot}
      gripper: ${gripper}
      cell: ${cell}
      motion_profile: ${motion_profile}
      placement_rate_per_min: ${placement_rate_per_min}
      seed: ${seed}
      real_time_factor: ${real_time_factor}
      detector: ${detector}
      camera.enabled: ${camera_enabled}
      line.station_spacing_m: ${station_spacing_m}
      pace.nodes: ${paced_nodes}  # lock-step: the sim never runs ahead of these by more than
                                  # pace.max_lag_s (config/sim.yaml)
  - name: raapwaste_perception
    executable: raapwaste-perception
    params_files: [config/common.yaml, config/perception.yaml]
    only_if: {detector: perception}
    paced: true
  - name: raapwaste_grasp_generator
    executable: raapwaste-grasp-generator
    paced: true
    per_robot: true
    params_files: [config/common.yaml, config/grasp_generator.yaml]
    parameters:
      gripper: ${gripper}
  - name: raapwaste_scheduler
    executable: raapwaste-scheduler
    paced: true
    per_robot: true
    params_files: [config/common.yaml, config/scheduler.yaml, 'config/scheduler/${robot}.yaml',
                   'config/scheduler/profiles/${motion_profile}.yaml']
    parameters:
      robot: ${robot}
      gripper: ${gripper}
      cell: ${cell}
      motion_profile: ${motion_profile}
      rule: ${rule}
      station.offset_m: ${station_offset_m}
  - name: raapwaste_executor
    executable: raapwaste-executor
    paced: true
    per_robot: true
    params_files: [config/common.yaml, config/executor.yaml]
    parameters:
      robot: ${robot}
      cell: ${cell}
      motion_profile: ${motion_profile}
  - name: raapwaste_sorting_controller
    executable: raapwaste-sorting-controller
    paced: true
    per_robot: true
    params_files: [config/common.yaml, config/sorting_controller.yaml]
    parameters:
      robot: ${robot}
      cell: ${cell}
      motion_profile: ${motion_profile}
      line.robot_id: ${line_robot_id}
      line.downstream_m: ${line_downstream_m}
  - name: raapwaste_metrics
    executable: raapwaste-metrics
    params_files: [config/common.yaml]
    parameters:
      duration_s: ${duration_s}
      report_dir: ${report_dir}
      progress_period_s: ${progress_period_s}
      robot: ${robot}
      cell: ${cell}
      motion_profile: ${motion_profile}
      rule: ${rule}
      placement_rate_per_min: ${placement_rate_per_min}
      seed: ${seed}
      detector: ${detector}
      gripper: ${gripper}
      line.station_spacing_m: ${station_spacing_m}
    ends_launch: true
  - name: raapwaste_viewer
    executable: raapwaste-viewer
    only_if: {view: true}
    params_files: [config/common.yaml]
    parameters:
      robot: ${robot}
      gripper: ${gripper}
      cell: ${cell}
      motion_profile: ${motion_profile}
