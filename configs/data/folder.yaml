# Any folder of BVH / ASF+AMC / C3D / .npz files: data=folder data.options.root=PATH
kind: folder
options:
  root: ???
  include: []
  exclude: []
  rig: null                 # a built-in rig name or the path of a rig YAML; null = detect
  fps: ${fps}
  on_error: warn
val_subjects: []
val_fraction: 0.1           # share of subjects (from file names like 07_01.bvh, or folders) held out
