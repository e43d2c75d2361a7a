# Options of motionprior.track (fields of motionprior.tracker.TrackerConfig).
template_size: [10, 20]     # template pixels (across, along) of every part
levels: 3                   # image pyramid levels, coarse to fine (at most)
min_body_px: 60.0           # px: use a level only where the body is at least this tall
iterations: 12              # LBFGS iterations per level
template_frames: 6          # frames averaged into each part's template (1 = Ju et al.)
anchor_weight: 1.0          # weight of the first frame's appearance in every template
noise: 0.3                  # robust residual scale, grey levels in [0, 1]
support_maps: true          # weight pixels by their visibility under the depth order
edge: 1.5                   # px: softness of the part outlines in the support maps
motion_sigma: 12.0          # px: spread of the constant-velocity prediction
motion_weight: 1.0
feedback_weight: 3.0        # weight of the 3D prediction (needs a prior)
feedback_sigma: 2.0         # px added to the 3D prediction's own std
feedback_robust: 3.0        # sigmas beyond which the 3D prediction's pull flattens (0 = quadratic)
feedback_every: 1           # frames between 3D forecasts (each predicts that many frames ahead)
feedback_history: 10        # recent frames the 3D prediction is conditioned on
length_slack: 1.15          # a segment may grow to this times its first-frame length
confidence_residual: 0.1    # residual at which a part's confidence falls to 1/e
shape_weight: 0.02          # keeps the shoulder and hip offsets near their first-frame values
detection_weight: 10.0      # weight of a detector's points, when detections are given (0 = ignore them)
detection_sigma: 0.02       # spread of a detected point at confidence 1, share of the body height
detection_robust: 3.0       # sigmas beyond which a detection's pull flattens (0 = quadratic)
detection_min_confidence: 0.5  # detected points below this confidence are not used
detection_restart: 0.1      # refit from the detected pose where two detections are this far off (body heights; 0 = never)
detection_undo_swaps: true  # relabel frames where the detector swapped left and right arms or legs
limb_search_steps: 2        # try each arm at -2..2 x limb_search_deg for its upper and lower segment before the fit (0 = off)
limb_search_deg: 25.0       # degrees between the searched angle offsets
limb_search_legs: false     # search the legs too (on JHMDB their coarse scores misled the fit)
limb_search_visibility: 0.5 # limbs less visible than this in the previous frame are not searched
limb_search_margin: 0.05    # a searched pose must beat the start by this share of its image term
flow_weight: 0.0            # weight of the optical flow's prediction of the arms (0 = off; beyond the paper)
flow_sigma: 8.0             # px: spread of that prediction
flow_robust: 3.0            # sigmas beyond which the flow's pull flattens (0 = quadratic)
flow_max_error: 0.005       # pixels whose forward-backward flow error exceeds this share of the body height are left out
flow_legs: false            # the flow predicts the legs too (on a real walk the crossing legs' flow misled the fit)
