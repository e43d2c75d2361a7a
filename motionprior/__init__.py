"""motionprior: Bayesian reconstruction of 3D human motion from single-camera video.

After Howe, Leventon & Freeman, "Bayesian Reconstruction of 3D Human Motion from Single-Camera
Video" (NIPS 1999): a Gaussian-mixture prior over short snippets of motion capture.
"""

from .camera import FittedCamera, OrthographicCamera, PinholeCamera
from .errors import CheckpointError, MotionFormatError, MotionPriorError, RigError
from .io import load_motion
from .motion import DEFAULT_FPS, Motion
from .prior import PriorConfig, SnippetPrior
from .reconstruct import Reconstruction, ReconstructConfig, reconstruct
from .skeleton import BONES, JOINT_NAMES, LR_SWAP, PARENTS, RIGID_BONES
from .snippets import SnippetLayout, make_snippets, mirror_snippets, snippets_from_motions
from .tracker import Track, TrackerConfig, track
from .io.keypoint_formats import load_keypoints
from .pipeline import KeypointsReconstruction, VideoReconstruction, lift_keypoints, reconstruct_video

__version__ = "0.1.0"

__all__ = [
    "BONES", "CheckpointError", "DEFAULT_FPS", "FittedCamera", "JOINT_NAMES", "KeypointsReconstruction", "LR_SWAP", "Motion",
    "MotionFormatError", "MotionPriorError", "OrthographicCamera", "PARENTS", "PinholeCamera", "PriorConfig",
    "RIGID_BONES",
    "Reconstruction", "ReconstructConfig", "RigError", "SnippetLayout", "SnippetPrior",
    "Track", "TrackerConfig", "VideoReconstruction", "lift_keypoints", "load_keypoints", "load_motion", "make_snippets", "mirror_snippets", "reconstruct",
    "reconstruct_video", "snippets_from_motions", "track",
]
