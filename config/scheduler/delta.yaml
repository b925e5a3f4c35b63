# The FANUC M-3iA/6S's motion timing for raapwaste-scheduler, over config/scheduler.yaml (the
# launch description adds config/scheduler/${robot}.yaml after it). Measure a change with
# `.venv/bin/python -m bench.bench_cycle --map` (cycle time, pick windows, the pick map).
raapwaste_scheduler:
  ros__parameters:
    # A delta's arms accelerate the tool far faster than a serial arm: 0.2 s for the 5 cm
    # descent and the 8 cm lift stay within its joint limits everywhere in its working
    # cylinder (0.15 s does too; 0.2 s leaves a margin for the payload).
    descent_duration_s: 0.2
    retreat_duration_s: 0.2
