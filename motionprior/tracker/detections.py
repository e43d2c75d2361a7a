"""A detector's 2D points as a second opinion for the patch tracker (beyond the paper).

Each frame's detections become one more :class:`~motionprior.tracker.fit.Prediction`: a robust
(Cauchy) pull of the model's points toward them, with a spread that grows as the detector's
confidence falls. The image term still places the patches; the detections keep a limb that
moves faster than the patch fit follows, or that the templates lost, from running away, and a
wrong detection in a frame or two costs little because the penalty turns logarithmic.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import torch

from ..errors import MotionPriorError
from ..io.keypoints2d import Keypoints2D
from ..skeleton import NUM_JOINTS
from .config import TrackerConfig
from .fit import Prediction


@dataclass(frozen=True)
class Detections:
    """Per-frame detected body points of a whole video.

    Attributes:
        points: ``(T, J, 2)`` float32 pixels in the video's resolution; NaN where none.
        confidence: ``(T, J)`` float32 in [0, 1]; 0 where none.
    """

    points: np.ndarray
    confidence: np.ndarray

    def without_swaps(self, min_confidence: float) -> "Detections":
        """These detections with the frames where left and right arms or legs were swapped
        relabelled (:func:`~motionprior.reconstruct.swaps.find_swaps`, on the points of at
        least ``min_confidence``)."""
        from ..reconstruct.swaps import undo_swaps

        points, confidence, swaps = undo_swaps(self.points, self.confidence, min_confidence)
        if not any(f.any() for f in swaps.values()):
            return self
        return Detections(points.astype(np.float32), confidence.astype(np.float32))

    def prediction(self, t: int, body_height_px: float, cfg: TrackerConfig) -> Prediction | None:
        """The pull toward frame ``t``'s detections, or ``None`` when it has no usable point.

        A point counts when its confidence is at least ``cfg.detection_min_confidence``; its
        spread is ``cfg.detection_sigma * body_height_px / sqrt(confidence)`` pixels.
        """
        if cfg.detection_weight <= 0 or t >= len(self.points):
            return None
        conf = self.confidence[t]
        use = (conf >= cfg.detection_min_confidence) & np.isfinite(self.points[t]).all(-1)
        if not use.any():
            return None
        pts = np.where(use[:, None], self.points[t], np.nan)
        sigma = cfg.detection_sigma * body_height_px / np.sqrt(np.maximum(conf, 1e-3))
        return Prediction(torch.as_tensor(pts, dtype=torch.float32), torch.as_tensor(sigma, dtype=torch.float32),
                          cfg.detection_weight, cfg.detection_robust or None)


def confirmed_confidence(confidence: torch.Tensor, points: torch.Tensor, seen: Prediction | None,
                         detection_confidence: np.ndarray, cfg: TrackerConfig) -> torch.Tensor:
    """A tracked point's confidence ``(J,)``, raised where a detection confirms it.

    Two sources that agree make a point surer than either: the confidence becomes at least the
    detection's, times ``exp(-d^2 / (2 (r s)^2))`` for a distance ``d`` between the tracked and
    detected point, ``s`` the detection's spread and ``r = max(1, cfg.detection_robust)``. A
    detection that disagrees lowers nothing (the image may be right).
    """
    if seen is None:
        return confidence
    ok = torch.isfinite(seen.points).all(-1)
    d = (points - torch.nan_to_num(seen.points)).norm(dim=-1)
    r = max(1.0, cfg.detection_robust)
    agree = torch.exp(-0.5 * (d / (r * seen.sigma)) ** 2)
    det = torch.as_tensor(detection_confidence, dtype=confidence.dtype)
    return torch.where(ok, torch.maximum(confidence, det * agree), confidence)


def as_detections(detections, num_frames: int, image_size: tuple[int, int]) -> Detections:
    """Check and convert detections for a video of ``num_frames`` frames of ``image_size (H, W)``.

    Args:
        detections: a :class:`~motionprior.io.keypoints2d.Keypoints2D` (from
            :func:`~motionprior.io.keypoints2d.load_mediapipe_json` or
            :func:`motionprior.detect.detect_video`), the path of a 2D points file (MediaPipe
            Pose output, ``detections.json`` of ``motionprior detect``, COCO, AlphaPose or MMPose
            keypoints JSON, OpenPose output or a VideoPose3D ``.npz``:
            :func:`~motionprior.io.keypoint_formats.load_keypoints`), or
            a ``(T, J, 2)`` array of pixels with NaN for missing points (confidence 1 elsewhere).
            Row ``t`` is video frame ``t``.

    Returns:
        :class:`Detections`.

    Example:
        >>> import numpy as np
        >>> d = as_detections(np.full((5, 20, 2), 50.0), 5, (100, 120))
        >>> d.points.shape, float(d.confidence.min())
        ((5, 20, 2), 1.0)
    """
    source = "detections"
    if isinstance(detections, (str, os.PathLike)):
        source = str(detections)
        if not os.path.exists(detections):
            raise MotionPriorError(f"detections file not found: {detections}")
        from ..io.keypoint_formats import load_keypoints

        detections = load_keypoints(detections)
    if isinstance(detections, Keypoints2D):
        source = detections.source
        if detections.image_size is not None and detections.image_size != tuple(image_size):
            raise MotionPriorError(
                f"{source}: the detections are for {detections.width}x{detections.height} px frames, "
                f"but the video's are {image_size[1]}x{image_size[0]}")
        points = np.asarray(detections.points, dtype=np.float32)
        conf = np.asarray(detections.confidence, dtype=np.float32)
    else:
        points = np.asarray(detections, dtype=np.float32)
        if points.ndim != 3 or points.shape[1:] != (NUM_JOINTS, 2):
            raise MotionPriorError(f"detections must be a Keypoints2D, a MediaPipe JSON path or a "
                                   f"(T, {NUM_JOINTS}, 2) array of pixels; got shape {points.shape}")
        conf = np.isfinite(points).all(-1).astype(np.float32)
    if len(points) != num_frames:
        raise MotionPriorError(f"{source}: {len(points)} frames of detections for a video of {num_frames} frames; "
                               "row t must be video frame t")
    ok = np.isfinite(points).all(-1)
    return Detections(np.where(ok[..., None], points, np.nan), np.where(ok, np.clip(conf, 0, 1), 0).astype(np.float32))
