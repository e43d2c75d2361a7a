"""Procedural human motion: the built-in default data (see :mod:`.motions`).

Example:
    >>> from motionprior.synth import generate_dataset, MOTION_KINDS
    >>> motions = generate_dataset(num_subjects=2, motions_per_subject=2, num_frames=30, seed=0)
    >>> len(motions), motions[0].joints.shape
    (4, (30, 20, 3))
"""

from .body import HEIGHT_RANGE, Body, Pose, forward_kinematics, random_body
from .motions import MOTION_KINDS, generate_dataset, generate_motion
from .video import SyntheticVideo, render_video, write_video

__all__ = ["HEIGHT_RANGE", "MOTION_KINDS", "Body", "Pose", "SyntheticVideo", "forward_kinematics",
           "generate_dataset", "generate_motion", "random_body", "render_video", "write_video"]
