# raapwaste record: what the recorder writes to a bag (ROS parameter file of node `recorder`).
# CLI options (--topics, --all, -o, --compression, --sim-time/--wall-time) override these.
recorder:
  ros__parameters:
    # The graph's topics; their types are discovered from the graph at run time.
    topics:
      - /camera/image_raw
      - /camera/camera_info
      - /raapwaste/detections
      - /raapwaste/grasps
      - /raapwaste/sim/events
      - /raapwaste/metrics
      - /raapwaste/executor/plan   # the plans begun: `raapwaste report BAG` draws them
      - /joint_states
      - /clock
    all_topics: false
    # Stamp messages with the graph's /clock (the simulator's, or a replay's), as every node does.
    use_sim_time: true
    compression: zstd          # MCAP chunk compression: zstd | lz4 | none
    chunk_size_bytes: 1048576  # uncompressed chunk size, bytes
    queue_depth: 100           # subscription queue depth, messages
    discovery_period_s: 0.2    # how often the graph is searched for the topics, s
    status_period_s: 10.0      # how often the message count is logged, s (0: never)
