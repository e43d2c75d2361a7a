"""The :class:`Motion` container: a sequence of 3D body points with its frame rate and origin."""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .atomic import atomic_write
from .errors import MotionPriorError
from .skeleton import BONES, JOINT_NAMES, LR_SWAP, NUM_JOINTS

#: Frame rate, in frames per second, that motions are resampled to unless told otherwise.
DEFAULT_FPS = 30.0


@dataclass(frozen=True)
class Motion:
    """A motion of the 20 body points.

    Attributes:
        joints: ``(T, J, 3)`` float32 positions in metres, Y up, ``J = 20`` in
            :data:`~motionprior.skeleton.JOINT_NAMES` order.
        fps: frames per second.
        source: where the motion came from (a file path, or a generator description).
        subject: identifier of the performer, used to hold out whole subjects.
        name: short name of the take.

    Example:
        >>> import numpy as np
        >>> m = Motion(np.zeros((5, 20, 3), np.float32), fps=30.0, source="zeros")
        >>> m.num_frames, m.duration
        (5, 0.16666666666666666)
    """

    joints: np.ndarray
    fps: float
    source: str = ""
    subject: str = ""
    name: str = ""
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        j = np.asarray(self.joints)
        if j.ndim != 3 or j.shape[1:] != (NUM_JOINTS, 3):
            raise MotionPriorError(
                f"Motion.joints must have shape (T, {NUM_JOINTS}, 3); got {tuple(j.shape)}"
            )
        if not np.isfinite(j).all():
            raise MotionPriorError(f"Motion.joints of {self.source or 'motion'} holds NaN or inf")
        if not (isinstance(self.fps, (int, float)) and self.fps > 0):
            raise MotionPriorError(f"Motion.fps must be a positive number; got {self.fps!r}")
        object.__setattr__(self, "joints", np.ascontiguousarray(j, dtype=np.float32))
        object.__setattr__(self, "fps", float(self.fps))

    @property
    def num_frames(self) -> int:
        return int(self.joints.shape[0])

    @property
    def duration(self) -> float:
        """Length in seconds, ``T / fps``."""
        return self.num_frames / self.fps

    def bone_lengths(self) -> np.ndarray:
        """Per-frame segment lengths, ``(T, 19)`` in metres, in :data:`BONES` order."""
        c, p = np.array(BONES).T
        return np.linalg.norm(self.joints[:, c] - self.joints[:, p], axis=-1)

    def mirrored(self) -> "Motion":
        """The left-right mirror image: x reflected and left/right labels swapped."""
        j = self.joints[:, list(LR_SWAP)].copy()
        j[..., 0] *= -1.0
        return replace(self, joints=j, name=f"{self.name}~mirror" if self.name else "mirror")

    def slice(self, start: int, stop: int | None = None) -> "Motion":
        return replace(self, joints=self.joints[start:stop])

    def resample(self, fps: float) -> "Motion":
        """Resample to ``fps``: exact decimation for integer ratios, else linear interpolation."""
        fps = float(fps)
        if fps <= 0:
            raise MotionPriorError(f"target fps must be positive; got {fps}")
        if abs(fps - self.fps) < 1e-6 or self.num_frames < 2:
            return replace(self, fps=fps) if self.num_frames < 2 else self
        ratio = self.fps / fps
        if abs(ratio - round(ratio)) < 1e-6 and round(ratio) >= 1:
            return replace(self, joints=self.joints[:: int(round(ratio))], fps=fps)
        t_new = np.arange(0.0, (self.num_frames - 1) / self.fps + 1e-9, 1.0 / fps)
        x = t_new * self.fps
        i0 = np.clip(np.floor(x).astype(int), 0, self.num_frames - 2)
        w = (x - i0)[:, None, None].astype(np.float32)
        j = (1 - w) * self.joints[i0] + w * self.joints[i0 + 1]
        return replace(self, joints=j, fps=fps)

    def save(self, path: str | os.PathLike) -> Path:
        """Write an ``.npz`` that :func:`motionprior.load_motion` reads back, atomically."""
        path = Path(path)
        if path.suffix != ".npz":
            raise MotionPriorError(f"Motion.save expects a .npz path; got {path}")

        def write(tmp: str) -> None:
            np.savez_compressed(
                tmp,
                format="motionprior.motion",
                version=np.int64(1),
                joints=self.joints,
                joint_names=np.array(JOINT_NAMES),
                fps=np.float64(self.fps),
                source=np.array(self.source),
                subject=np.array(self.subject),
                name=np.array(self.name),
            )

        return atomic_write(path, write, suffix=".tmp.npz")
