# The paper's prior: k-means into K clusters, a truncated SVD (rank 50) per cluster.
num_components: 32
rank: 50
var_floor: 1.0e-4           # m^2: no direction of any component has less variance (1 cm std)
kmeans_restarts: 3
kmeans_iters: 100
em_iters: 0                 # > 0: exact mixture-of-PPCA EM after k-means/SVD (beyond the paper)
em_prune: 1.0e-4
seed: 0
snippets:
  length: 11
  stride: 1
  mirror: true              # add left-right mirror images of every training snippet
