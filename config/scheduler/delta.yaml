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
    # The first contact a decision considers, after the plan's start (scheduler.yaml: 0.6 s,
    # the UR5e's 0.45 s descent and a margin). The delta's approach from a chute takes
    # 0.21-0.32 s with its 0.2 s descent, so 0.6 s kept it waiting above the chute ~0.3 s a
    # cycle. 0.3 s: headless, PR 60, seed 1, 600 s, ST 39.5 -> 44.3/min (0.45 s gives the same
    # picks: the approach, not the lead, decides them); the UR5e and the gantry gain nothing
    # from a lower lead (their approaches are longer).
    min_lead_s: 0.3
