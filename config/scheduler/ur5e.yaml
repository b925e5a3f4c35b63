# The UR5e's motion timing for raapwaste-scheduler, over config/scheduler.yaml (the launch
# description adds config/scheduler/${robot}.yaml after it). Measured with
# .venv/bin/python -m bench.bench_scheduler --cycle (feasible share and cycle time per setting).
raapwaste_scheduler:
  ros__parameters:
    # The Cartesian motions are limited by the arm's joint accelerations (5 rad/s^2, as UR's
    # own ur_moveit_config): a 0.35 s descent or retreat fails the shoulder's acceleration or
    # jerk for most grasps, 0.45 / 0.5 s fail only a few at the belt's far edge.
    descent_duration_s: 0.45
    retreat_duration_s: 0.5
