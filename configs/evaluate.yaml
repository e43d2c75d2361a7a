# python train/evaluate.py [data=cmu] [split=subjects|cross_rig] [max_cases=8] [protocol=orthographic|real_camera]
defaults:
  - data: synthetic
  - prior: default
  - reconstruct: default
  - logger: tensorboard
  - _self_

fps: 30
protocol: orthographic      # orthographic: the paper's camera, variants a-e; real_camera: pinhole cameras (real_camera:)
split: subjects             # subjects: the data config's held-out subjects; cross_rig: hold out a rig's folder
holdout_rig: daz            # for split=cross_rig: motions whose path contains this folder are the test set
max_cases: 8                # held-out motions evaluated (the first ones, sorted by name)
max_frames: 300             # frames per case
variants: [a_clean, b_noise2px, c_missing20, d_outliers5, e_all]
methods: [ours, ours_fast, ours_no_robust, ours_no_alignment, ours_no_contact, autograd_only, single_gaussian, nearest, mlp, flat]
mlp_epochs: 3
autograd_steps: 150
seed: 0
real_camera:                # protocol=real_camera (motionprior.evaluation.real_camera)
  variants: [p_clean, p_detector, p_swaps]
  methods: [ours, ours_orthographic, tcn, mlp, nearest, flat]
  clip_frames: 150          # held-out motions cut into clips of this many frames, one camera each
  max_clips: 16             # clips evaluated, evenly spread over the held-out ones
  tcn_epochs: 60
  tcn_channels: 512
  tcn_blocks: 2             # receptive field 3^(blocks+1): 27 frames
  mlp_epochs: 20
  cache: null               # a folder: the learned baselines are trained once per training set and settings
table: ${hydra:runtime.output_dir}/evaluation.md
progress: true

hydra:
  run:
    dir: outputs/evaluate/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
