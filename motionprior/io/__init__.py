"""Reading motion capture: BVH, CMU ASF/AMC, C3D markers and motionprior ``.npz``."""

from .load import MOTION_SUFFIXES, Override, builtin_overrides, find_motion_files, load_motion, subject_of
from .rig import JointTracks, RigMap, apply_rig, builtin_rigs, detect_rig, load_rig, parse_rig

__all__ = [
    "MOTION_SUFFIXES", "JointTracks", "Override", "RigMap", "apply_rig", "builtin_overrides",
    "builtin_rigs", "detect_rig", "find_motion_files", "load_motion", "load_rig", "parse_rig",
    "subject_of",
]
