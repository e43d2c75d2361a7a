# The built-in default: procedurally generated motions (no files needed).
kind: synthetic
options:
  num_subjects: 12
  motions_per_subject: 8
  num_frames: 150
  fps: ${fps}
  kinds: null               # null = every kind in motionprior.synth.MOTION_KINDS
  seed: 0
val_subjects: []
val_fraction: 0.25          # hold out this share of the generated subjects
