# Options of motionprior.reconstruct (fields of motionprior.reconstruct.ReconstructConfig).
sigma: 2.0            # px: inlier noise of a 2D point
outlier_rate: 0.05    # prior probability that a point is an outlier
outlier_sigma: 1.0    # std of the outlier density, in 2D body sizes
robust: true
outlier_screen: 0.1   # body sizes from a point's running-median track that start the EM at weight 0 (0 = off)
stride: 5             # frames between snippet starts (< 11 blends overlapping snippets)
num_yaw_starts: 8     # multi-start yaw search
em_iters: 3
keep_hypotheses: 5    # per snippet, for the sequence-level (DP) choice
screen_components: 8  # components kept per hypothesis after the first (all-component) E-step
screen_rank: 12       # directions per component in that screening E-step
top_components: 8     # components given the exact E-steps
exact_dim: 150        # leading directions of the global covariance for the exact E-step
exact_iters: 1        # camera and weight updates after exact E-steps, before the last one
exact_screen_dim: 90  # > 0: rank the top components by an exact E-step in this many directions first (faster)
exact_screen_missing: true  # that screen for windows with missing points too (false: all their components in full)
exact_components: 2   # components given the full exact_dim solve after that screen
exact_hypothesis_gap: 50.0  # nats: hypotheses this far behind their window's best keep the screen's solution (0: all solved in full)
exact_prune_gap: 300.0  # nats: hypotheses this far behind after the camera update skip the final E-step (0: off)
iter_screen_dim: 30   # > 0: the exact_iters E-steps solve in full only the best component in this many directions
iter_dim: 90          # > 0: the exact_iters E-steps in this many directions instead of exact_dim
refine_steps: 0       # autograd steps on the full eq. (2) objective after EM
refine_lr: 0.01
closed_form: true     # false = autograd-only MAP (ablation; needs refine_steps > 0)
align_depth: true
smooth_s: 0.0         # s: Gaussian smoothing of the stitched joints (0 = off): less jitter, a little less accuracy
depth_smooth_s: 0.1   # s: Gaussian smoothing of the depth alone (0 = off): fewer depth flips between windows
restore_detail: true  # give back the 2D detail the prior smooths over, as far as the input's measured noise allows
detail_band_s: 0.133  # s: the Gaussian that splits that residual into a slow and a fast band
fix_bone_lengths: true  # hold every bone at its median length over the sequence
flip_weight: 100.0    # nats per m^2 of disagreement between overlapping snippets
ground_contact: true
fix_sliding: true     # also remove planted feet's sliding in the ground plane
contact_smooth: 0.05  # s: smoothness time scale of the depth-slip correction
slide_smooth: 0.05    # s: smoothness time scale of the sliding correction
contact_speed_smooth: 0.1    # s: smoothing of the feet before the contact detector's speed test
contact_hysteresis: 2.0      # the detector's looser thresholds, x its strict ones, that extend a contact run
lock_feet: true       # pin planted feet to their contact position (knees re-solved by two-bone IK)
lock_blend: 3         # frames the foot locking fades in and out over
adapt_proportions: true   # match the 2D source's bone proportions to the prior's, and back
proportion_quantile: 0.95 # quantile of a bone's 2D length taken as its full length
proportion_tolerance: 0.03 # relative mismatch left alone (only the excess is corrected)
max_bone_factor: 1.6      # proportion factors clipped to [1/1.6, 1.6]
pitch: 0.0            # rad, known camera tilt
roll: 0.0
workers: 0            # threads solving the windows in parallel (0 = one per torch thread)
