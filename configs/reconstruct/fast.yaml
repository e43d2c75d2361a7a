# About twice as fast as the default, for a few mm more error: fewer yaw starts, hypotheses
# and exactly solved components (ReconstructConfig.fast()).
defaults:
  - default
  - _self_
num_yaw_starts: 6
keep_hypotheses: 3
top_components: 3
