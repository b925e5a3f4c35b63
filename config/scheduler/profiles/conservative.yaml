# `--motion-profile conservative`: the motions of the figures before the per-robot cells
# (every segment of the transfer starts and ends at rest), over config/scheduler.yaml and
# config/scheduler/<robot>.yaml.
raapwaste_scheduler:
  ros__parameters:
    descent_blend_fraction: 0.0
    retreat_blend_fraction: 0.0
    release_in_passing: false
