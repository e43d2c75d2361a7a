# Per-file corrections applied by load_motion, matched against the file's path (fnmatch glob on
# the POSIX path). Keys: fps (the true frame rate when the header is wrong), drop_first (frames to
# drop at the start), rig (force a rig map).
- match: "*/daz/salsa/*.bvh"
  fps: 60          # the headers say 120 fps; the takes are 60 fps
