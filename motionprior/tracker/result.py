"""The typed result of :func:`motionprior.track`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .body import BodyConstants, part_polygons
from .config import TrackerConfig


@dataclass
class Track:
    """A 2D track of the 20 body points.

    ``T`` tracked frames (from the init frame to the end), ``J = 20`` points, ``Q = 14`` parts.

    Attributes:
        points: ``(T, J, 2)`` float32 pixels (u right, v down), in the video's resolution.
        confidence: ``(T, J)`` in [0, 1], from the parts' visibility and their residuals: it
            falls where a part is covered or lost. ``reconstruct(points, prior, confidence)``
            takes both.
        params: ``(T, 34)`` patch-model parameters (see :mod:`motionprior.tracker.body`).
        part_visibility: ``(T, Q)`` mean support-map visibility of every part.
        part_residual: ``(T, Q)`` mean robust residual of every part against its template.
        part_depth: ``(T, Q)`` the depth order used (smaller is nearer).
        frames: ``(T,)`` video frame index of every row.
        image_size: ``(H, W)`` pixels.
        fps: frames per second of the video.
        constants: the body model's per-person constants.
        config: the options used.
        seconds: wall time of the tracking.
    """

    points: np.ndarray
    confidence: np.ndarray
    params: np.ndarray
    part_visibility: np.ndarray
    part_residual: np.ndarray
    part_depth: np.ndarray
    frames: np.ndarray
    image_size: tuple[int, int]
    fps: float
    constants: BodyConstants
    config: TrackerConfig
    seconds: float = 0.0

    @property
    def num_frames(self) -> int:
        return int(self.points.shape[0])

    def save(self, path) -> Path:
        """Write the track as ``.npz`` (all arrays) or ``.json`` (points, confidence, frames,
        with the body point names), atomically."""
        from ..atomic import atomic_write, atomic_write_json
        from ..skeleton import JOINT_NAMES

        path = Path(path)
        if path.suffix == ".npz":
            arrays = dict(points=self.points, confidence=self.confidence, params=self.params,
                          part_visibility=self.part_visibility, part_residual=self.part_residual,
                          part_depth=self.part_depth, frames=self.frames, image_size=np.array(self.image_size),
                          fps=np.array(self.fps), joint_names=np.array(JOINT_NAMES))
            return atomic_write(path, lambda tmp: np.savez_compressed(tmp, **arrays), suffix=".npz")
        if path.suffix == ".json":
            from ..io.keypoints2d import points_json

            doc = points_json(self.points, self.confidence, self.frames, self.image_size, self.fps)
            return atomic_write_json(path, doc)
        from ..errors import MotionPriorError
        raise MotionPriorError(f"Track.save writes .npz or .json; got {path}")

    def polygons(self) -> np.ndarray:
        """``(T, Q, 4, 2)`` corners of every patch, pixels (for drawing overlays)."""
        return part_polygons(torch.as_tensor(self.params, dtype=self.constants.widths.dtype), self.constants).numpy()
