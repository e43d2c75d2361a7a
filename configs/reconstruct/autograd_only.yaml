# Ablation: no closed-form step, only autograd MAP from the mean snippet at every yaw start.
defaults:
  - default
  - _self_
closed_form: false
refine_steps: 200
