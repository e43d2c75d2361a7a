# The default prior refined by exact EM for the mixture of probabilistic PCAs.
defaults:
  - default
  - _self_
em_iters: 5
