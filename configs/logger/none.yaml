kind: none
log_dir: null
num_samples: 0
max_figure_components: 0
