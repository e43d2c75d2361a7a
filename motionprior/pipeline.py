"""``reconstruct_video``: the paper's system end to end (video -> 2D track -> 3D motion).

The tracker runs with the prior's 3D feedback (each next frame predicted by the snippet prior
conditioned on the recent track), then the whole track is lifted by :func:`reconstruct` with
the tracker's per-point confidence (a point it lost counts as missing; the others are inliers
a priori in proportion to their confidence).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import torch

from .camera.models import OrthographicCamera, PinholeCamera
from .errors import MotionPriorError
from .io.keypoints2d import Keypoints2D
from .reconstruct import Reconstruction, ReconstructConfig, reconstruct
from .reconstruct.swaps import LIMB_GROUPS
from .reconstruct.swaps import undo_swaps as relabel_swaps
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
    """``(T, J)`` pixels between ``points (T, J, 2)`` and the 3D motion seen by its camera: a
    pinhole camera's projection, or the orthographic render at the sequence scale (each frame's
    image offset fitted to its confident points)."""
    cam = res.camera
    if cam is not None and cam.model == "pinhole":
        from .reconstruct.perspective import reprojection_px

        return reprojection_px(res.joints3d, torch.as_tensor(points), cam.focal, cam.center).numpy()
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


def default_camera(camera, image_size) -> OrthographicCamera | PinholeCamera | None:
    """The camera of a lift whose image size (``(W, H)`` or ``None``) is known: ``camera`` as
    given, else a :class:`~motionprior.PinholeCamera` of that size (focal length and tilt
    estimated); without an image size, the orthographic camera (nothing says where the
    principal point is)."""
    if camera is not None:
        if not isinstance(camera, (OrthographicCamera, PinholeCamera)):
            raise MotionPriorError(f"camera must be a motionprior.OrthographicCamera or PinholeCamera (or None); "
                                   f"got {type(camera).__name__}")
        return camera
    return None if image_size is None else PinholeCamera(tuple(int(v) for v in image_size))


def _lift_points(points: np.ndarray, confidence: np.ndarray, prior, solver, min_confidence: float,
                 fps: float | None, camera=None, subject_height: float | None = None
                 ) -> tuple[Reconstruction, FrameDiagnostics]:
    """:func:`reconstruct` of 2D points with their confidence (under ``min_confidence``:
    missing), the inlier noise from the body's size unless ``solver`` sets it."""
    if isinstance(solver, ReconstructConfig):
        rcfg = solver
    else:
        opts = dict(solver or {})
        opts.setdefault("sigma", track_sigma(points))
        rcfg = ReconstructConfig(**opts)
    conf = np.where(confidence >= min_confidence, confidence, 0.0)
    if (conf > 0).sum() == 0:
        conf = np.ones_like(confidence)  # every point unsure: still lift what was found, as plain points
    res = reconstruct(points, prior, confidence=conf, config=rcfg, fps=fps, camera=camera,
                      subject_height=subject_height)
    pts = np.where((conf > 0)[..., None], points, np.nan)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # frames without a point: NaN
        rep = reprojection(res, pts)
        diag = FrameDiagnostics(
            confidence=np.asarray(confidence).mean(1), reprojection_px=np.nanmean(np.where(conf > 0, rep, np.nan), 1),
            joint_std_mm=1000 * res.joint_std.mean(1).numpy(), inlier=res.inlier_prob.mean(1).numpy())
    return res, diag


@dataclass
class KeypointsReconstruction:
    """The result of :func:`lift_keypoints`. ``T`` frames, ``J = 20``.

    Attributes:
        keypoints: the 2D points lifted (:class:`~motionprior.io.keypoints2d.Keypoints2D`).
        reconstruction: the :class:`~motionprior.reconstruct.Reconstruction`, ``joints3d``
            ``(T, J, 3)`` metres in the camera frame.
        diagnostics: :class:`FrameDiagnostics` per frame.
        fps: the frame rate the points were lifted at.
        seconds: the time the lift took.
        frames: ``(T,)`` the keypoint row (video frame) of every row of the reconstruction:
            the rows from the first to the last with a point at ``min_confidence`` or above.
        points2d, confidence: ``(T, J, 2)`` pixels and ``(T, J)``: the points lifted, in those
            rows, with any left/right swaps undone.
        swaps: ``{"arms", "legs"}`` -> ``(T,)`` bool, the rows whose labels were swapped back
            (:func:`~motionprior.reconstruct.swaps.find_swaps`; all False with
            ``undo_swaps=False``).
    """

    keypoints: Keypoints2D
    reconstruction: Reconstruction
    diagnostics: FrameDiagnostics
    fps: float
    seconds: float
    frames: np.ndarray
    points2d: np.ndarray
    confidence: np.ndarray
    swaps: dict[str, np.ndarray]


#: :func:`lift_keypoints`' default: points under this confidence count as missing.
LIFT_MIN_CONFIDENCE = 0.2


def lift_keypoints(keypoints, prior, solver: ReconstructConfig | dict | None = None,
                   min_confidence: float = LIFT_MIN_CONFIDENCE,
                   fps: float | None = None, image_size: tuple[int, int] | None = None,
                   undo_swaps: bool = True, camera: OrthographicCamera | PinholeCamera | None = None,
                   subject_height: float | None = None) -> KeypointsReconstruction:
    """Lift a 2D detector's keypoints to 3D (no tracking): any file :func:`~motionprior.io.
    keypoint_formats.load_keypoints` reads (motionprior, MediaPipe, COCO, OpenPose) or a
    :class:`~motionprior.io.keypoints2d.Keypoints2D`.

    Args:
        keypoints: a path or a :class:`~motionprior.io.keypoints2d.Keypoints2D`.
        prior: a :class:`~motionprior.SnippetPrior`.
        solver: options of :func:`~motionprior.reconstruct` (a config or a dict of fields);
            unless it sets ``sigma``, the inlier noise is 1 % of the body's image height
            (:func:`track_sigma`), as for a track.
        min_confidence: points less confident than this count as missing; the others are
            inliers a priori in proportion to their confidence. The frames before the first
            and after the last such point are left out.
        fps: the points' frame rate where the file does not state it (default: the prior's).
        image_size: ``(height, width)`` where the file does not state it.
        undo_swaps: relabel the frames where the detector swapped left and right arms or legs
            (:mod:`~motionprior.reconstruct.swaps`) before the lift.
        camera: the camera model (:func:`default_camera`): by default a
            :class:`~motionprior.PinholeCamera` of the keypoints' image size, its focal length
            and tilt estimated; :class:`~motionprior.OrthographicCamera` for the paper's model.
        subject_height: the person's standing height, metres, where known (pinhole camera).

    Returns:
        :class:`KeypointsReconstruction`.

    Example:
        >>> import motionprior as mp                                            # doctest: +SKIP
        >>> out = mp.lift_keypoints("clip_keypoints/", mp.SnippetPrior.load("prior.pt"), fps=25)  # doctest: +SKIP
        >>> out.reconstruction.save_bvh("clip.bvh")                             # doctest: +SKIP
    """
    from .io.keypoint_formats import load_keypoints

    kp = keypoints if isinstance(keypoints, Keypoints2D) else load_keypoints(keypoints, image_size, fps)
    if not (isinstance(min_confidence, (int, float)) and 0.0 <= min_confidence <= 1.0):
        raise MotionPriorError(f"lift_keypoints: min_confidence must be in [0, 1]; got {min_confidence!r}")
    rate = float(kp.fps or fps or prior.layout.fps)
    seen = ((kp.confidence >= min_confidence) & np.isfinite(kp.points).all(-1)).any(1).nonzero()[0]
    if len(seen) == 0:
        raise MotionPriorError(f"{kp.source}: no point has a confidence of {min_confidence:g} or more; nothing "
                               "to lift (lower min_confidence?)")
    frames = np.arange(seen[0], seen[-1] + 1)  # no made-up motion before the person appears or after they leave
    t0 = time.perf_counter()
    pts = np.asarray(kp.points[frames], dtype=np.float64)
    conf = np.asarray(kp.confidence[frames], dtype=np.float64)
    swaps = {name: np.zeros(len(frames), dtype=bool) for name in LIMB_GROUPS}
    if undo_swaps:  # decided on the points the lift uses, applied to all
        pts, conf, swaps = relabel_swaps(pts, conf, min_confidence)
    size = None if kp.width is None or kp.height is None else (kp.width, kp.height)
    res, diag = _lift_points(pts, conf, prior, solver, min_confidence, rate, default_camera(camera, size),
                             subject_height)
    return KeypointsReconstruction(kp, res, diag, rate, time.perf_counter() - t0, frames, pts, conf, swaps)


def reconstruct_video(video, init, prior, tracker: TrackerConfig | dict | None = None,
                      solver: ReconstructConfig | dict | None = None, feedback: bool = True,
                      min_confidence: float = 0.05, progress: bool = False,
                      fps: float | None = None, detections=None,
                      camera: OrthographicCamera | PinholeCamera | None = None,
                      subject_height: float | None = None) -> VideoReconstruction:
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
        camera: the camera model of the lift (:func:`default_camera`): by default a
            :class:`~motionprior.PinholeCamera` of the frames' size, focal length and tilt
            estimated. subject_height: the person's standing height, metres, where known.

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
    if progress:
        print(f"reconstruct: lifting {tr.num_frames} frames", flush=True)
    size = None if tr.image_size is None else (int(tr.image_size[1]), int(tr.image_size[0]))
    res, diag = _lift_points(tr.points, tr.confidence, prior, solver, min_confidence, tr.fps,
                             default_camera(camera, size), subject_height)  # at the prior's rate, and back
    t2 = time.perf_counter()
    return VideoReconstruction(tr, res, res.joints3d.numpy(), res.joint_std.numpy(), tr.frames, diag,
                               (t1 - t0, t2 - t1))
