# The CMU motion capture in $MOTIONPRIOR_DATA/mocap/cmu: three BVH rigs plus ASF/AMC.
kind: folder
options:
  root: ${oc.env:MOTIONPRIOR_DATA}/mocap/cmu
  include: []               # subfolders of root; empty = all of it
  # standard.bvh: a 3-frame reference skeleton; 01_01.bvh: the same take as 01_01.amc
  exclude: [daz/standard.bvh, original/fairmotion/01_01.bvh]
  rig: null                 # null = detect each file's rig from its joint names
  fps: ${fps}
  on_error: warn            # warn = skip a bad file with a warning; raise = stop
val_subjects: ["7", "131"]  # whole subjects held out (subject 7's walks, subject 131)
val_fraction: 0.0
