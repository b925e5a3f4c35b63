# The gantry's motion timing for raapwaste-scheduler, over config/scheduler.yaml (the launch
# description adds config/scheduler/${robot}.yaml after it).
raapwaste_scheduler:
  ros__parameters:
    descent_duration_s: 0.3
    retreat_duration_s: 0.3
