# Values every RaapWaste node shares.
/**:
  ros__parameters:
    use_sim_time: true   # the simulator owns the clock and publishes /clock
