# The UR5e's motion timing for raapwaste-scheduler, over config/scheduler.yaml (the launch
# description adds config/scheduler/${robot}.yaml after it). Measure a change with
# `.venv/bin/python -m bench.bench_cycle --map` (cycle time, pick windows, the pick map).
raapwaste_scheduler:
  ros__parameters:
    # The Cartesian motions are limited by the arm's joint accelerations (5 rad/s^2, as UR's
    # own ur_moveit_config): a 0.35 s descent or retreat fails the shoulder's acceleration or
    # jerk for most grasps. In front of the base (y < -0.1) the shoulder lift needs up to 1.7x
    # its jerk for a 5 cm descent in 0.45 s and 1.3x its acceleration for an 8 cm lift in
    # 0.5 s: a 3 cm descent and a 5 cm lift in 0.6 s open that part of the belt (its pick
    # window at y = -0.2 from 1.1 s to 2.0 s) for 0.1 s more per cycle.
    approach_height_m: 0.03
    descent_duration_s: 0.45
    retreat_height_m: 0.05
    retreat_duration_s: 0.6
