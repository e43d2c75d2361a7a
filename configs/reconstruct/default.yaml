# Options of motionprior.reconstruct (fields of motionprior.reconstruct.ReconstructConfig).
sigma: 2.0            # px: inlier noise of a 2D point
outlier_rate: 0.05    # prior probability that a point is an outlier
outlier_sigma: 1.0    # std of the outlier density, in 2D body sizes
robust: true
stride: 2             # frames between snippet starts (< 11 blends overlapping snippets)
num_yaw_starts: 8     # multi-start yaw search
em_iters: 6
keep_hypotheses: 4    # per snippet, for the sequence-level (DP) choice
top_components: 3     # components kept per snippet after the first E-step
leftover_correction: true   # match the image to the noise level (off: smoother subspace MAP)
refine_steps: 0       # autograd steps on the full eq. (2) objective after EM
refine_lr: 0.01
closed_form: true     # false = autograd-only MAP (ablation; needs refine_steps > 0)
align_depth: true
flip_weight: 200.0    # nats per m^2 of disagreement between overlapping snippets
ground_contact: true
pitch: 0.0            # rad, known camera tilt
roll: 0.0
