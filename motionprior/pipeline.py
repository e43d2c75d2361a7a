"""``reconstruct_video``: the paper's system end to end (video -> 2D track -> 3D motion).

The tracker runs with the prior's 3D feedback (each next frame predicted by the snippet prior
conditioned on the recent track), then the whole track is lifted by :func:`reconstruct` with
the tracker's per-point confidence (a point it lost counts as missing; the others are inliers
a priori in proportion to their confidence).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .reconstruct import Reconstruction, ReconstructConfig, reconstruct
from .tracker import Track, TrackerConfig, track


@dataclass
class FrameDiagnostics:
    """Per-frame figures, ``(T,)`` each.

    Attributes:
        confidence: mean 2D confidence of the track.
        reprojection_px: mean distance between the tracked points and the 3D motion rendered
            with its snippet cameras (pixels; confident points only).
        joint_std_mm: mean posterior std of the joints, mm.
        inlier: mean inlier probability of the points.
    """

    confidence: np.ndarray
    reprojection_px: np.ndarray
    joint_std_mm: np.ndarray
    inlier: np.ndarray


@dataclass
class VideoReconstruction:
    """The result of :func:`reconstruct_video`. ``T`` tracked frames, ``J = 20``.

    Attributes:
        track: the 2D :class:`~motionprior.tracker.Track` (points ``(T, J, 2)`` pixels).
        reconstruction: the :class:`~motionprior.Reconstruction` of the track.
        joints3d: ``(T, J, 3)`` metres, camera frame (x right, y down, z away).
        joint_std: ``(T, J)`` posterior std, metres.
        frames: ``(T,)`` video frame index of every row.
        diagnostics: :class:`FrameDiagnostics`.
        seconds: wall time (tracking, reconstruction).
    """

    track: Track
    reconstruction: Reconstruction
    joints3d: np.ndarray
    joint_std: np.ndarray
    frames: np.ndarray
    diagnostics: FrameDiagnostics
    seconds: tuple[float, float]


def reprojection(res: Reconstruction, points: np.ndarray) -> np.ndarray:
    """``(T, J)`` pixels between ``points (T, J, 2)`` and the 3D motion rendered orthographically
    at the sequence scale (each frame's image offset fitted to its confident points)."""
    proj = res.scale[0].item() * res.joints3d[..., :2].double().numpy()
    ok = np.isfinite(points).all(-1)
    off = np.nanmedian(np.where(ok[..., None], points - proj, np.nan), axis=1)   # (T, 2)
    return np.linalg.norm(points - proj - off[:, None], axis=-1)


def track_sigma(points: np.ndarray, share: float = 0.01, floor: float = 2.0) -> float:
    """The inlier noise (pixels) for lifting a track: ``share`` of the body's median image
    height, at least ``floor``. A tracker's errors grow with the body's size in pixels, so the
    2 px that suit a 200 px body are too tight for a person filmed at 720p."""
    ok = np.isfinite(points).all(-1)
    rows = ok.any(1)                                     # frames with any tracked point
    if not rows.any():
        return float(floor)
    v = np.where(ok, points[..., 1], np.nan)[rows]
    height = np.median(np.nanmax(v, 1) - np.nanmin(v, 1))
    return float(max(floor, share * height))


def reconstruct_video(video, init, prior, tracker: TrackerConfig | dict | None = None,
                      solver: ReconstructConfig | dict | None = None, feedback: bool = True,
                      min_confidence: float = 0.05, progress: bool = False,
                      fps: float | None = None, detections=None) -> VideoReconstruction:
    """Track a video from its frame-1 initialisation, then reconstruct the 3D motion.

    Args:
        video: a video file (or folder of frames), or a ``(T, H, W, 3)`` uint8 RGB array.
        init: an init JSON path (``{"frame": 0, "points": {...}}``) or a ``(J, 2)`` array of
            pixels (NaN = unknown).
        prior: the :class:`~motionprior.SnippetPrior`.
        tracker, solver: options of :func:`~motionprior.track` and
            :func:`~motionprior.reconstruct` (a config or a dict of fields). Unless ``solver``
            is a config or sets ``sigma``, the inlier noise is :func:`track_sigma` of the track.
        feedback: feed the prior's 3D prediction back into the tracker.
        min_confidence: 2D points below this confidence count as missing in the lift; the
            others' confidences are the lift's outlier priors (:func:`~motionprior.reconstruct.api.outlier_priors`).
        progress: print progress.
        fps: frame rate of a ``video`` array, recorded in the track (see :func:`~motionprior.track`).
        detections: optional 2D detections of every frame, favoured by the tracker (see
            :func:`~motionprior.track`).

    Returns:
        :class:`VideoReconstruction`.

    Example:
        >>> import motionprior as mp                                              # doctest: +SKIP
        >>> out = mp.reconstruct_video("clip.mp4", "init.json", mp.SnippetPrior.load("prior.pt"))  # doctest: +SKIP
        >>> out.joints3d.shape                                                    # doctest: +SKIP
        (120, 20, 3)
    """
    tcfg = tracker if isinstance(tracker, TrackerConfig) else TrackerConfig.from_options(None, **(tracker or {}))
    t0 = time.perf_counter()
    tr = track(video, init, prior=prior if feedback else None, config=tcfg, progress=progress, fps=fps,
               detections=detections)
    t1 = time.perf_counter()
    if isinstance(solver, ReconstructConfig):
        rcfg = solver
    else:
        opts = dict(solver or {})
        opts.setdefault("sigma", track_sigma(tr.points))
        rcfg = ReconstructConfig(**opts)
    conf = np.where(tr.confidence >= min_confidence, tr.confidence, 0.0)
    if (conf > 0).sum() == 0:
        conf = np.ones_like(tr.confidence)  # every point unsure: still lift what was tracked, as plain points
    if progress:
        print(f"reconstruct: lifting {tr.num_frames} frames", flush=True)
    res = reconstruct(tr.points, prior, confidence=conf, config=rcfg, fps=tr.fps)  # at the prior's rate, and back
    t2 = time.perf_counter()
    pts = np.where((conf > 0)[..., None], tr.points, np.nan)
    rep = reprojection(res, pts)
    diag = FrameDiagnostics(
        confidence=tr.confidence.mean(1), reprojection_px=np.nanmean(np.where(conf > 0, rep, np.nan), 1),
        joint_std_mm=1000 * res.joint_std.mean(1).numpy(), inlier=res.inlier_prob.mean(1).numpy())
    return VideoReconstruction(tr, res, res.joints3d.numpy(), res.joint_std.numpy(), tr.frames, diag,
                               (t1 - t0, t2 - t1))
