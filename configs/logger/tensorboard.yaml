kind: tensorboard
log_dir: ${hydra:runtime.output_dir}/tensorboard
num_samples: 8              # snippets drawn from the prior for the samples figure
max_figure_components: 16   # component means drawn as stick figures
