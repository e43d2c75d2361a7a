"""``track()``: follow the patch model through a video from a frame-1 initialisation."""

from __future__ import annotations

import time

import numpy as np
import torch

from ..body_parts import PART_NAMES
from ..errors import MotionPriorError
from ..io.video import as_frames
from ..skeleton import NUM_JOINTS
from .appearance import TemplateBank
from .body import PART_END, PART_START, constants_from_points, fit_parameters
from .config import TrackerConfig
from .detections import as_detections, confirmed_confidence
from .feedback import forecasts
from .flow import flow_prediction
from .fit import FrameFit, Prediction, evaluate_frame, fit_frame, frame_energy, order_scores
from .init import InitPose, complete_pose, init_from_array, read_init
from .pyramid import image_pyramid
from .result import Track
from .search import search_limbs

#: Parts that touch every body point (for its confidence).
_JOINT_PARTS = [[q for q in range(len(PART_NAMES)) if j in (PART_START[q], PART_END[q])] or [PART_NAMES.index("torso")]
                for j in range(NUM_JOINTS)]


def depth_orders(dtype=torch.float64) -> torch.Tensor:
    """``(4, Q)`` candidate depth orders without 3D: one side nearer (left, right), or both arms
    in front of the torso (legs led by either side). Within a limb the far end is nearer."""
    out = []
    for arms, legs in (((-1, 1), (-1, 1)), ((1, -1), (1, -1)), ((-1.1, -1), (-0.5, 0.5)), ((-1, -1.1), (0.5, -0.5))):
        d = []
        for p in PART_NAMES:
            if p == "torso":
                d.append(0.0)
            elif p == "head":
                d.append(-0.2)
            else:
                side, kind = p.split("_", 1)
                base = (arms if kind in ("upper_arm", "forearm", "hand") else legs)[0 if side == "l" else 1]
                d.append(base - 0.01 * ("forearm shin".split().count(kind) + 2 * (kind in ("hand", "foot"))))
        out.append(d)
    return torch.tensor(out, dtype=dtype)


def pyramid_levels(body_height_px: float, cfg: TrackerConfig) -> int:
    """Pyramid levels for a body this tall at full resolution: ``cfg.levels`` at most, and none
    where the body would be under ``cfg.min_body_px`` tall (always at least one)."""
    fit = 1
    while fit < cfg.levels and body_height_px / 2 ** fit >= cfg.min_body_px:
        fit += 1
    return fit


def _resolve_init(init, image_size) -> InitPose:
    if isinstance(init, InitPose):
        pose = init
    elif isinstance(init, (np.ndarray, torch.Tensor)) or (isinstance(init, (list, tuple)) and len(init) == NUM_JOINTS):
        pose = init_from_array(np.asarray(init, dtype=np.float64), 0, image_size)
    else:
        pose = read_init(init, image_size)
    return pose


def _confidence(fit: FrameFit, cfg: TrackerConfig) -> tuple[torch.Tensor, torch.Tensor]:
    part = fit.visibility * torch.exp(-fit.residual / cfg.confidence_residual)
    joint = torch.stack([part[q].mean() for q in _JOINT_PARTS])
    return part.clamp(0, 1), joint.clamp(0, 1)


def track(video, init, prior=None, config: TrackerConfig | None = None, progress: bool = False,
          fps: float | None = None, detections=None, **options) -> Track:
    """Track the 20 body points through a video with the cardboard-people patch model.

    Args:
        video: a video file path (or a folder of frames), or a ``(T, H, W, 3)`` uint8 RGB array.
        init: the frame-1 initialisation: the path of an init JSON file
            (``{"frame": 0, "points": {"pelvis": [u, v], ...}}``, a subset of the points is
            allowed), or a ``(J, 2)`` array of pixels with NaN for unknown points (frame 0).
        prior: a :class:`~motionprior.SnippetPrior`; when given, its 3D prediction of each next
            frame (conditioned on the recent track) is favoured, and sets the depth order.
        config: a :class:`TrackerConfig`; keyword ``options`` override its fields.
        progress: print one line per 25 frames.
        fps: frame rate recorded in the track, for a ``video`` array (a file's own rate is read
            from it); 30 when neither gives one.
        detections: optional 2D detections of every video frame, favoured in the objective
            (beyond the paper): a :class:`~motionprior.io.keypoints2d.Keypoints2D`, the path
            of a MediaPipe Pose JSON file, or a ``(T, J, 2)`` array of pixels (NaN: missing);
            see :func:`~motionprior.tracker.detections.as_detections`.

    Returns:
        :class:`Track` from the init frame to the last frame.

    Example:
        >>> import motionprior as mp                                               # doctest: +SKIP
        >>> tr = mp.track("clip.mp4", "init.json", prior=mp.SnippetPrior.load("prior.pt"))  # doctest: +SKIP
        >>> res = mp.reconstruct(tr.points, prior, confidence=tr.confidence)       # doctest: +SKIP
    """
    cfg = TrackerConfig.from_options(config, **options)
    frames, video_fps = as_frames(video)
    T, H, W = frames.shape[:3]
    pose = _resolve_init(init, (H, W))
    if pose.frame >= T:
        raise MotionPriorError(f"the init is for frame {pose.frame}, but the video has {T} frames")
    det = None if detections is None else as_detections(detections, T, (H, W))
    if det is not None and cfg.detection_undo_swaps:
        det = det.without_swaps(cfg.detection_min_confidence)
    t0 = time.perf_counter()
    full = torch.as_tensor(complete_pose(pose.points), dtype=torch.float32)
    body_px = float(full[:, 1].max() - full[:, 1].min())
    levels = pyramid_levels(body_px, cfg)
    if min(H, W) < 2 ** (levels - 1) * 8:
        raise MotionPriorError(f"frames of {W}x{H} px are too small for {levels} pyramid levels")
    const = constants_from_points(full)
    p0 = fit_parameters(full, const)
    orders = depth_orders(torch.float32)
    order = 0
    bank = TemplateBank(cfg.template_frames, cfg.anchor_weight)
    pyr = image_pyramid(frames[pose.frame], levels)
    first = fit_frame_at(pyr, const, p0, orders[order], cfg)
    bank.add(first.appearance, first.support)
    fits = [first]
    depths = [orders[order]]
    rate = float(fps or video_fps or 30.0)
    # the forecast conditions on feedback_history frames of the prior's rate, in the video's time
    history = cfg.feedback_history
    if prior is not None:
        history = max(2, round(cfg.feedback_history * rate / float(prior.layout.fps)))
    confs = [torch.where(torch.as_tensor(np.array(pose.given)), 1.0, 0.5).to(torch.float32)]
    upcoming = None
    for t in range(pose.frame + 1, T):
        pyr = image_pyramid(frames[t], levels)
        prev = fits[-1]
        before = fits[-2] if len(fits) > 1 else prev
        start = prev.params + 0.5 * (prev.params - before.params)
        preds = []
        if cfg.motion_weight > 0:
            q = prev.points + 0.5 * (prev.points - before.points)
            preds.append(Prediction(q, torch.full((NUM_JOINTS,), cfg.motion_sigma, dtype=torch.float32), cfg.motion_weight))
        flow = flow_prediction(frames[t - 1], frames[t], prev, const, _JOINT_PARTS, body_px, cfg)
        if flow is not None:
            preds.append(flow)
        seen = det.prediction(t, body_px, cfg) if det is not None else None
        if seen is not None:
            preds.append(seen)
        depth = None
        if prior is not None and cfg.feedback_weight > 0:
            ahead = (t - pose.frame - 1) % cfg.feedback_every
            if ahead == 0:  # one reconstruction predicts the next feedback_every frames
                hist = np.stack([f.points.numpy() for f in fits[-history:]])
                hc = np.stack([c.numpy() for c in confs[-history:]])
                upcoming = forecasts(prior, hist, hc, cfg.feedback_every, fps=rate)
            fc = None if upcoming is None else upcoming[ahead]
            if fc is not None:
                preds.append(Prediction(fc.points.float(), torch.sqrt(fc.sigma.float() ** 2 + cfg.feedback_sigma ** 2),
                                        cfg.feedback_weight, cfg.feedback_robust or None))
                depth = fc.part_depth.float()
        if depth is None:
            order = _best_order(pyr, bank, const, start, orders, order, cfg)
            depth = orders[order]
        lv = min(cfg.levels, len(pyr)) - 1
        start = search_limbs(start, const, pyr[lv], bank.template(lv), bank.weight(lv), depth, prev.visibility, preds, cfg, lv)
        fit = fit_frame(pyr, bank, const, start, p0, depth, preds, cfg)
        if seen is not None:
            fit = _restart_from_detections(fit, seen, pyr, bank, const, p0, depth, preds, body_px, cfg)
        part_conf, conf = _confidence(fit, cfg)
        bank.add(fit.appearance, fit.support, quality=part_conf)
        if seen is not None:
            conf = confirmed_confidence(conf, fit.points, seen, det.confidence[t], cfg)
        fits.append(fit)
        depths.append(depth)
        confs.append(conf)
        if progress and (t - pose.frame) % 25 == 0:
            print(f"track: frame {t}/{T - 1}, {(t - pose.frame) / (time.perf_counter() - t0):.1f} frames/s", flush=True)
    stack = lambda xs: torch.stack(xs).numpy()
    return Track(
        points=stack([f.points for f in fits]).astype(np.float32), confidence=stack(confs).astype(np.float32),
        params=stack([f.params for f in fits]), part_visibility=stack([f.visibility for f in fits]),
        part_residual=stack([f.residual for f in fits]), part_depth=stack(depths),
        frames=np.arange(pose.frame, T), image_size=(H, W), fps=rate, constants=const,
        config=cfg, seconds=time.perf_counter() - t0)


def _restart_from_detections(fit: FrameFit, seen: Prediction, pyr, bank, const, p0, depth, preds, body_px: float,
                             cfg: TrackerConfig) -> FrameFit:
    """Where confident detections disagree with the fit, fit again from the detected pose and
    keep whichever has the lower objective: a limb the patch fit lost comes back, while a
    wrong detection loses the comparison to the image."""
    if cfg.detection_restart <= 0:
        return fit
    ok = torch.isfinite(seen.points).all(-1)
    far = (fit.points - seen.points).norm(dim=-1) > cfg.detection_restart * body_px
    if int((far & ok).sum()) < 2:
        return fit
    pose = torch.where(ok[:, None], seen.points, fit.points)
    other = fit_frame(pyr, bank, const, fit_parameters(pose, const), p0, depth, preds, cfg)
    e_fit = frame_energy(pyr, bank, const, fit.params, p0, depth, preds, cfg)
    e_other = frame_energy(pyr, bank, const, other.params, p0, depth, preds, cfg)
    return other if e_other < e_fit else fit


def fit_frame_at(pyr, const, params, depth, cfg) -> FrameFit:
    """The first frame: its own appearance at the initial parameters."""
    return evaluate_frame(pyr, _Blank(pyr, const, params, cfg), const, params, depth, cfg)


class _Blank:
    """A template bank before any frame: the frame's own appearance, fully known."""

    def __init__(self, pyr, const, params, cfg):
        from .appearance import level_affines, sample_parts
        from .body import part_affines
        A = part_affines(params, const, cfg.template_size)
        self._app = [sample_parts(img, level_affines(A, lv), cfg.template_size) for lv, img in enumerate(pyr)]

    def template(self, level):
        return self._app[level]

    def weight(self, level):
        return torch.ones_like(self._app[level][:, 0])


def _best_order(pyr, bank, const, params, orders, current: int, cfg, margin: float = 0.02) -> int:
    """Index of the candidate depth order whose visible pixels match their templates best at
    ``params`` (the current one unless another is better by ``margin``)."""
    if not cfg.support_maps:
        return current
    lv = min(1, len(pyr) - 1)
    with torch.no_grad():
        e = order_scores(params, const, pyr[lv], bank.template(lv), bank.weight(lv), orders, cfg, lv)
    best = int(e.argmin())
    return best if e[best] < (1 - margin) * e[current] else current
