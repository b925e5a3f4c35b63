# Values every RaapWaste node shares.
/**:
  ros__parameters:
    use_sim_time: true   # the simulator owns the clock and publishes /clock
    # A pipelined plan starts this long after the current plan's end (the sorting controller);
    # the scheduler's look-ahead rules assume the same pause between plans.
    handover_margin_s: 0.1
