# Ju, Black & Yacoob (1996) as published: each template is the previous frame only.
defaults:
  - default
  - _self_
template_frames: 1
anchor_weight: 0.0
