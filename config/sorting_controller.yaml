# raapwaste-sorting-controller (raapwaste_bt/node.py). Times are sim seconds; ranges in
# raapwaste_bt/config.py and raapwaste_bt/node.py.
raapwaste_sorting_controller:
  ros__parameters:
    tick_rate_hz: 20.0          # results tick the tree at once (no waiting for the timer)
    plan_lead_s: 0.5            # fresh plan: start this long after now
    # handover_margin_s: in config/common.yaml (the scheduler's rules assume the same pause)
    queue_next_plan: true       # the pipelined plan waits at the executor behind the running one
    prefetch_lead_s: 1.0        # ask for the next plan 1 s before the running one ends (sees more)
    handover_lag_factor: 2.5    # without the queue: or this times the measured end-to-result lag
    handover_lag_decay: 0.9
    min_start_lead_s: 0.02     # a pipelined plan starting sooner is dropped
    request_timeout_s: 5.0
    retry_period_s: 0.5
    max_attempts: 2             # failed attempts at one object before it is skipped
    grasp_verify_delay_s: 0.1
    execute_margin_s: 5.0
    release_timeout_s: 3.0
    home_timeout_s: 20.0
    wait_at_home: true          # with no plan, wait above the belt at home, not above a bin
    robot: ur5e
    gripper: vacuum
    home_lead_s: 0.3
    claim_lapse_s: 1.0                # a line of robots: a silent robot's claims lapse after this
    claim_announce_period_s: 0.1      # a line of robots: heartbeat of the claim announcements
    claim_keep_s: 30.0                # a line of robots: a piece taken stays claimed this long
    claim_commit_lead_s: 0.3          # a line of robots: a claim stands this long before its plan starts
    snapshot_every_n_ticks: 5
