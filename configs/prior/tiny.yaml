# A small, fast prior for smoke tests and the demo on little data.
defaults:
  - default
  - _self_
num_components: 4
rank: 10
kmeans_restarts: 1
kmeans_iters: 30
snippets:
  length: 11
  stride: 2
  mirror: true
