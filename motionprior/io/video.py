"""Reading and writing video as RGB frames (OpenCV), with clear errors."""

from __future__ import annotations

import os
from collections.abc import Iterator
from itertools import islice
from numbers import Real
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import MotionPriorError


def _decode(path: Path) -> tuple[Iterator[np.ndarray], float]:
    """``(frames, fps)``: the ``(H, W, 3)`` uint8 RGB frames of a video file or image folder,
    decoded one at a time (close the iterator to release the file), and the frame rate."""
    import cv2

    if not path.exists():
        raise MotionPriorError(f"video {path}: no such file or folder")
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp"))
        if not files:
            raise MotionPriorError(f"video folder {path}: holds no .png/.jpg frames")

        def images():
            for f in files:
                img = cv2.imread(str(f), cv2.IMREAD_COLOR)
                if img is None:
                    raise MotionPriorError(f"video frame {f}: OpenCV cannot read it as an image")
                yield cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        return images(), 30.0
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        cap.release()
        raise MotionPriorError(f"video {path}: OpenCV cannot open it (not a video, or an unsupported codec)")
    fps = float(cap.get(cv2.CAP_PROP_FPS)) or 30.0

    def decoded():
        try:
            while True:
                ok, img = cap.read()
                if not ok:
                    return
                yield cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
        finally:
            cap.release()
    return decoded(), fps if np.isfinite(fps) and fps > 0 else 30.0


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
    path = Path(path)
    it, fps = _decode(path)
    try:
        frames = list(islice(it, max_frames))
    finally:
        it.close()
    if not frames:
        raise MotionPriorError(f"video {path}: no frame could be decoded")
    if len({f.shape for f in frames}) != 1:
        raise MotionPriorError(f"video {path}: the frames differ in size")
    return np.stack(frames), fps


def read_frame(path: str | os.PathLike, index: int) -> np.ndarray:
    """Frame ``index`` (0-based) of a video file or image folder as ``(H, W, 3)`` uint8 RGB.

    Frames are decoded in order up to ``index`` (seeking is not frame-exact for every codec),
    keeping one at a time.
    """
    path = Path(path)
    it, _ = _decode(path)
    count = 0
    try:
        for count, img in enumerate(it, 1):
            if count == index + 1:
                return img
    finally:
        it.close()
    raise MotionPriorError(f"video {path}: frame {index} asked for, but it has only {count} frames")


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
