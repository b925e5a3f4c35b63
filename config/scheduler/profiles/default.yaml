# How the scheduler's motions blend under `--motion-profile default`, over config/scheduler.yaml
# and config/scheduler/<robot>.yaml (the launch description adds this file last). Measure a
# change with `.venv/bin/python -m bench.bench_cycle --map`.
raapwaste_scheduler:
  ros__parameters:
    # The approach takes over the descent's first half: it ends where the tool is half-way
    # down and moving down at the descent's speed there, instead of stopping above the
    # object; the descent's second half still meets the object vertically at belt speed.
    # bench_cycle's mean cycle in each robot's own cell (0 -> 0.5): UR5e 2.56 -> 2.36 s,
    # delta 1.00 -> 0.89 s, gantry 1.68 -> 1.54 s.
    descent_blend_fraction: 0.5
    # The transfer to the bin takes over from the lift half-way, where the tool has risen half
    # the lift and rises fastest: Ruckig from the lift's moving state (position, velocity,
    # acceleration) to above the bin. 0.5 takes 0.28 s off the UR5e's cycle in its own cell
    # (bench_cycle: 3.14 -> 2.85 s); more lifts the piece too little before the transfer.
    retreat_blend_fraction: 0.5
    # The cup vents (the fingers open) while the transfer still decelerates, as early as the
    # piece's free fall still lands whole in the bin's opening (raapwaste_scheduler.release):
    # the dwell at rest above the bin goes.
    release_in_passing: true
