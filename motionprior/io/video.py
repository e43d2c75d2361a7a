"""Reading and writing video as RGB frames (OpenCV), with clear errors."""

from __future__ import annotations

import os
from numbers import Real
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import MotionPriorError


def read_video(path: str | os.PathLike, max_frames: int | None = None) -> tuple[np.ndarray, float]:
    """Decode a video file, or a folder of images (sorted by name).

    Args:
        path: a video file OpenCV can read, or a folder of ``.png``/``.jpg`` frames.
        max_frames: stop after this many frames.

    Returns:
        ``(frames (T, H, W, 3) uint8 RGB, fps)``; a folder of images reports 30 fps.

    Example:
        >>> frames, fps = read_video("clip.mp4")              # doctest: +SKIP
        >>> frames.shape                                      # doctest: +SKIP
        (40, 240, 320, 3)
    """
    import cv2

    path = Path(path)
    if not path.exists():
        raise MotionPriorError(f"video {path}: no such file or folder")
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp"))
        if not files:
            raise MotionPriorError(f"video folder {path}: holds no .png/.jpg frames")
        frames = []
        for f in files[:max_frames]:
            img = cv2.imread(str(f), cv2.IMREAD_COLOR)
            if img is None:
                raise MotionPriorError(f"video frame {f}: OpenCV cannot read it as an image")
            frames.append(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))
        if len({f.shape for f in frames}) != 1:
            raise MotionPriorError(f"video folder {path}: the frames differ in size")
        return np.stack(frames), 30.0
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise MotionPriorError(f"video {path}: OpenCV cannot open it (not a video, or an unsupported codec)")
        fps = float(cap.get(cv2.CAP_PROP_FPS)) or 30.0
        frames = []
        while max_frames is None or len(frames) < max_frames:
            ok, img = cap.read()
            if not ok:
                break
            frames.append(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))
    finally:
        cap.release()
    if not frames:
        raise MotionPriorError(f"video {path}: no frame could be decoded")
    return np.stack(frames), fps if np.isfinite(fps) and fps > 0 else 30.0


def as_frames(video) -> tuple[np.ndarray, float | None]:
    """A video path or a ``(T, H, W, 3)`` uint8 RGB array -> ``(frames, fps or None)``."""
    if isinstance(video, (str, os.PathLike)):
        return read_video(video)
    arr = np.asarray(video)
    if arr.ndim != 4 or arr.shape[-1] != 3 or arr.shape[0] < 1:
        raise MotionPriorError(f"video must be a file path or a (T, H, W, 3) RGB array; got shape {arr.shape}")
    if arr.dtype != np.uint8:
        raise MotionPriorError(f"video frames must be uint8 RGB; got dtype {arr.dtype}")
    return arr, None


def write_video(path: str | os.PathLike, frames: np.ndarray, fps: float) -> Path:
    """Write ``frames (T, H, W, 3)`` uint8 RGB as an mp4 (``mp4v``) at ``fps``, atomically.

    Example:
        >>> import numpy as np, tempfile, os
        >>> out = write_video(os.path.join(tempfile.mkdtemp(), "clip.mp4"),
        ...                   np.zeros((3, 32, 48, 3), np.uint8), fps=30)
        >>> out.name
        'clip.mp4'
    """
    import cv2

    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.shape[0] < 1 or frames.dtype != np.uint8:
        raise MotionPriorError(
            f"frames must be a (T, H, W, 3) uint8 RGB array with T >= 1; got shape "
            f"{tuple(frames.shape)}, dtype {frames.dtype}")
    if isinstance(fps, bool) or not isinstance(fps, (Real, np.floating, np.integer)) or not np.isfinite(float(fps)):
        raise MotionPriorError(f"fps must be a finite number; got {fps!r}")
    fps = float(fps)
    if fps <= 0:
        raise MotionPriorError(f"fps must be positive; got {fps}")
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise MotionPriorError(f"write_video writes .mp4 files; got {path}")
    h, w = frames.shape[1:3]

    def write(tmp: str) -> None:
        writer = cv2.VideoWriter(tmp, cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
        if not writer.isOpened():
            raise MotionPriorError(f"OpenCV could not open an mp4v video writer for {path}")
        try:
            for frame in frames:
                writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        finally:
            writer.release()

    return atomic_write(path, write, suffix=".mp4")
