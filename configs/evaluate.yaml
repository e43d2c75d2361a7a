# python train/evaluate.py [data=cmu] [split=subjects|cross_rig] [max_cases=8]
defaults:
  - data: synthetic
  - prior: default
  - reconstruct: default
  - logger: tensorboard
  - _self_

fps: 30
split: subjects             # subjects: the data config's held-out subjects; cross_rig: hold out a rig's folder
holdout_rig: daz            # for split=cross_rig: motions whose path contains this folder are the test set
max_cases: 8                # held-out motions evaluated (the first ones, sorted by name)
max_frames: 300             # frames per case
variants: [a_clean, b_noise2px, c_missing20, d_outliers5, e_all]
methods: [ours, ours_fast, ours_no_robust, ours_no_alignment, ours_no_contact, autograd_only, single_gaussian, nearest, mlp, flat]
mlp_epochs: 3
autograd_steps: 150
seed: 0
table: ${hydra:runtime.output_dir}/evaluation.md
progress: true

hydra:
  run:
    dir: outputs/evaluate/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
