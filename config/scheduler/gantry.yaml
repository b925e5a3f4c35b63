# The gantry's motion timing for raapwaste-scheduler, over config/scheduler.yaml (the launch
# description adds config/scheduler/${robot}.yaml after it). Measure a change with
# `.venv/bin/python -m bench.bench_cycle --map` (cycle time, pick windows, the pick map).
raapwaste_scheduler:
  ros__parameters:
    descent_duration_s: 0.3
    retreat_duration_s: 0.3
