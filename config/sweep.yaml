# raapwaste sweep (raapwaste_launch/sweep.py): the grid of trials and how to run it.
# Command-line options override these; checked by raapwaste_launch.sweep.SweepConfig.
# The default grid is the paper's (Figs. 7 and 8): UR5e and delta, FIFO and SPT, PR 5..30/min.
raapwaste_sweep:
  ros__parameters:
    robots: [ur5e, delta]          # ur5e | delta | gantry
    gripper: vacuum                # vacuum | finger
    rules: [FIFO, SPT]             # FIFO | SPT | LIFO | SSPT | LPT | SD | LD | SLACK | LOOKAHEAD
    placement_rates_per_min: [5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
    seeds: [1]                     # one trial per seed and grid cell
    duration_s: 600.0              # sim seconds per trial
    mode: headless                 # headless (one process, no DDS) | graph (full node graph)
    workers: 0                     # parallel headless trials; 0 = os.cpu_count()
    planning_time_scale: 1.0       # headless: sim s per wall s of planning (0 = instant)
    output_dir: runs/sweep         # relative to the repository
