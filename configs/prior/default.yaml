# The paper's prior (k-means into K clusters, a truncated SVD of rank 50 per cluster), fit in
# coordinates whitened by the training covariance so the discarded variance keeps its shape.
num_components: 32
rank: 50
var_floor: 1.0e-6           # m^2: smallest variance of any direction of the whitening covariance
whiten: true                # false = the paper's isotropic leftover variance (see prior=paper)
points_per_direction: 40    # a cluster of n snippets keeps at most n/40 of its rank directions (0 = off)
kmeans_restarts: 3
kmeans_iters: 100
em_iters: 0                 # > 0: exact mixture-of-PPCA EM after k-means/SVD (beyond the paper)
em_prune: 1.0e-4
seed: 0
snippets:
  length: 11
  stride: 1
  mirror: true              # add left-right mirror images of every training snippet
