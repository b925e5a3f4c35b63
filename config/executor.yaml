# raapwaste-executor (raapwaste_executor/node.py). Units in the names; ranges in config.py.
# Timeout and start tolerance follow MoveIt's trajectory execution defaults.
raapwaste_executor:
  ros__parameters:
    start_tolerance_rad: 0.01        # MoveIt allowed_start_tolerance
    timeout_scaling: 1.1             # MoveIt allowed_execution_duration_scaling
    timeout_margin_s: 0.5            # MoveIt allowed_goal_duration_margin
    disturbance_threshold_rad: 0.2   # tracking error that stops the robot as disturbed
    tracking_time_slack_s: 0.05      # latency allowance of the tracking comparison, sim s
    tracking_latency_wall_s: 0.15    # ... at least this x the real-time factor; deadlines grow as much
    gripper_timeout_s: 2.0
    hold_time_s: 0.1                 # time_from_start of the hold point after a stop
    monitor_rate_hz: 50.0            # deadline checks and timed segment sends, on the (sim) clock
    standstill_speed_rps: 0.01
    diagnostics_period_s: 1.0
    joint_state_wait_s: 2.0          # a goal before the first /joint_states waits this long
    segment_send_lead_s: 0.5         # stamped segments go out this early, sim s (see config.py)
    queue_depth: 1                   # the next pipelined plan may wait behind the running one
