# Exactly the paper's model: the variance outside each cluster's rank-50 basis is isotropic.
defaults:
  - default
  - _self_
whiten: false
points_per_direction: 0     # always the full rank 50, as the paper
var_floor: 1.0e-4           # m^2: no direction of any component has less variance (1 cm std)
