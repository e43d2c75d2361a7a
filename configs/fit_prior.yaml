# python train/fit_prior.py [data=synthetic|cmu|folder] [prior=default|paper|em|tiny] [checkpoint=PATH]
defaults:
  - data: synthetic
  - prior: default
  - logger: tensorboard
  - _self_

fps: 30                     # frame rate of the snippets (the paper used 20-30)
checkpoint: ${hydra:runtime.output_dir}/prior.pt
progress: true

hydra:
  run:
    dir: outputs/fit_prior/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
