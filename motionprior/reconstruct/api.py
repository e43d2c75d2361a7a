"""``reconstruct()``: 2D points in, 3D motion out (paper section 3)."""

from __future__ import annotations

import math
import numbers
from dataclasses import replace

import numpy as np
import torch

from ..camera.models import FittedCamera, OrthographicCamera, PinholeCamera
from ..errors import MotionPriorError
from ..skeleton import JOINT_NAMES, NUM_JOINTS
from .bones import fix_bone_lengths
from .config import ReconstructConfig
from .contact import gaussian_smooth
from .exact import chosen_point_variance
from .frame_rate import resample_points, slot_points, to_input_rate
from .image_detail import restore_image_detail
from .parallel import map_parts, window_parts
from .proportions import rescale_bones
from .result import Reconstruction
from .solver import resolve_snippets, solve_snippets
from .stitch import align_depths, blend, camera_points, choose_hypotheses, transition_costs
from .windows import Prepared, cut_windows, outlier_priors, prepare, window_starts, windowed

__all__ = ["MIN_BODY_PX", "cut_windows", "outlier_priors", "reconstruct", "window_starts", "windowed"]


#: A body narrower and shorter than this (pixels) in every frame cannot be lifted; below it the
#: points are most likely normalised coordinates, not pixels.
MIN_BODY_PX = 4.0


def _as_cpu_float64(x) -> torch.Tensor:
    """A tensor or array as a CPU float64 tensor (a tensor on another device is copied)."""
    return (x.detach() if torch.is_tensor(x) else torch.as_tensor(np.asarray(x))).to("cpu", torch.float64)


def _validate(points2d, confidence, prior) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
    devices = sorted({str(b.device) for b in prior.buffers()})
    if devices != ["cpu"]:
        raise MotionPriorError(f"reconstruct() solves on the CPU (float64 batched solves); the prior's buffers are on "
                               f"{', '.join(devices)}: pass prior.cpu() or a CPU copy of it")
    pts = _as_cpu_float64(points2d)
    if pts.dim() != 3 or pts.shape[1:] != (NUM_JOINTS, 2) or pts.shape[0] < 1:
        raise MotionPriorError(f"points2d must have shape (T, {NUM_JOINTS}, 2) with T >= 1, pixels; "
                               f"got {tuple(pts.shape)}")
    mask = torch.isfinite(pts).all(-1)
    conf = None
    if confidence is not None:
        conf = _as_cpu_float64(confidence)
        if conf.shape != pts.shape[:2]:
            raise MotionPriorError(f"confidence must have shape (T, {NUM_JOINTS}) = {tuple(pts.shape[:2])}; "
                                   f"got {tuple(conf.shape)}")
        if not torch.isfinite(conf).all() or (conf < 0).any() or (conf > 1).any():
            raise MotionPriorError("confidence must be finite and within [0, 1] (0 = missing)")
        mask &= conf > 0
    if not mask.any():
        raise MotionPriorError("every 2D point is missing (NaN or confidence 0); nothing to reconstruct")
    m, two = mask[..., None], mask.sum(1) >= 2
    extent = torch.where(m, pts, -torch.inf).amax(1) - torch.where(m, pts, torch.inf).amin(1)  # (T, 2)
    span = float(extent[two].amax()) if bool(two.any()) else math.inf  # the widest frame's, over the points seen
    if span < MIN_BODY_PX:
        raise MotionPriorError(f"the 2D body spans at most {span:.3g} px in any frame; points2d must be pixels "
                               f"(normalised coordinates? multiply u by the image width and v by its height)")
    names = tuple(prior.layout.joint_names)
    if names != JOINT_NAMES:
        raise MotionPriorError(f"the prior models joints {names[:4]}..., not motionprior's 20 body points; "
                               "train a prior on motionprior.JOINT_NAMES")
    return pts, mask, conf


def reconstruct(points2d, prior, confidence=None, config: ReconstructConfig | None = None,
                fps: float | None = None, camera: OrthographicCamera | PinholeCamera | None = None,
                subject_height: float | None = None, **options) -> Reconstruction:
    """Lift 2D body points to 3D with the snippet prior (MAP of paper eq. 2 per snippet, stitched).

    Args:
        points2d: ``(T, J, 2)`` pixels (u right, v down), ``J = 20`` in
            :data:`~motionprior.JOINT_NAMES` order; NaN marks a missing point. Any ``T >= 1``:
            a sequence shorter than a snippet is padded with missing frames and reconstructed.
            Points outside the image are allowed.
        prior: a :class:`~motionprior.SnippetPrior` on the CPU (the solves run there in
            float64; points on another device are copied).
        confidence: optional ``(T, J)`` in [0, 1]; 0 means missing. With the outlier process
            (the default) a point of confidence ``c`` is a priori an inlier with probability
            ``c * (1 - outlier_rate)`` (:func:`outlier_priors`).
        config: a :class:`ReconstructConfig`; keyword ``options`` override its fields.
        fps: the input's frame rate. ``None`` (or the prior's own rate) lifts the frames as
            they are; another rate is brought to the prior's for the lift (a snippet covers a
            fixed time) and the result back to the input's ``T`` frames
            (:mod:`~motionprior.reconstruct.frame_rate`).
        camera: ``None`` or :class:`~motionprior.camera.OrthographicCamera`: the paper's
            orthographic camera with the config's (or the camera's) known tilt. A
            :class:`~motionprior.camera.PinholeCamera`: perspective, with the focal length and
            the tilt it leaves ``None`` estimated for the sequence
            (:mod:`~motionprior.reconstruct.pinhole`); ``joints3d`` then has absolute depth.
        subject_height: with a pinhole camera, the person's standing height in metres
            (0.5-2.5), which fixes the absolute size (default: the prior's body-size
            distribution given the image).

    Returns:
        :class:`Reconstruction`, ``joints3d`` ``(T, J, 3)`` metres in the camera frame and
        ``camera`` the :class:`~motionprior.camera.FittedCamera` (``res.world_joints()`` is
        ``joints3d`` in its world frame).

    Example:
        >>> import motionprior as mp                                       # doctest: +SKIP
        >>> prior = mp.SnippetPrior.load("prior.pt")                       # doctest: +SKIP
        >>> res = mp.reconstruct(points2d, prior, camera=mp.PinholeCamera((1920, 1080)))  # doctest: +SKIP
        >>> res.joints3d.shape, res.camera.focal                           # doctest: +SKIP
        (torch.Size([120, 20, 3]), 1874.2)
    """
    cfg = replace(config or ReconstructConfig(), **options) if options else (config or ReconstructConfig())
    if camera is not None and not isinstance(camera, (OrthographicCamera, PinholeCamera)):
        raise MotionPriorError(f"camera must be a motionprior.OrthographicCamera or PinholeCamera (or None); "
                               f"got {type(camera).__name__}")
    if isinstance(camera, OrthographicCamera):
        if subject_height is not None:
            raise MotionPriorError("subject_height needs a PinholeCamera: an orthographic lift has no absolute size")
        tilt = {k: v for k, v in (("pitch", camera.pitch), ("roll", camera.roll)) if v is not None}
        cfg = replace(cfg, **tilt) if tilt else cfg
        camera = None
    if isinstance(camera, PinholeCamera):
        from .perspective import check_camera_config, check_subject_height

        check_camera_config(cfg, camera)
        subject_height = check_subject_height(subject_height)
    elif subject_height is not None:
        raise MotionPriorError("subject_height needs a PinholeCamera: an orthographic lift has no absolute size")
    pts, mask, conf = _validate(points2d, confidence, prior)
    prior_fps = float(prior.layout.fps)
    lift = lambda p, m, c: _lift(p, m, c, prior, cfg, camera, subject_height)
    if fps is not None:
        if isinstance(fps, bool) or not isinstance(fps, numbers.Real) or not math.isfinite(fps) or fps <= 0:
            raise MotionPriorError(f"fps must be a positive number of frames per second; got {fps!r}")
        if abs(float(fps) - prior_fps) > 1e-3 * prior_fps:
            T = pts.shape[0]
            bring = slot_points if fps < prior_fps else resample_points
            pts, mask, conf = bring(pts, mask, conf, float(fps), prior_fps)
            if not mask.any():
                raise MotionPriorError(f"no 2D point is observed in two neighbouring frames, so none survives "
                                       f"resampling from {fps} to the prior's {prior_fps} frames/s")
            return to_input_rate(lift(pts, mask, conf), T, float(fps))
    return lift(pts, mask, conf)


def _lift(pts: torch.Tensor, mask: torch.Tensor, conf: torch.Tensor | None, prior,
          cfg: ReconstructConfig, camera: PinholeCamera | None = None,
          subject_height: float | None = None) -> Reconstruction:
    """:func:`reconstruct` of validated points at the prior's frame rate."""
    prep = prepare(pts, mask, conf, prior, cfg)
    if camera is not None:
        from .pinhole import lift_pinhole

        return lift_pinhole(prep, prior, cfg, camera, subject_height)
    return _lift_orthographic(prep, prior, cfg)


def _lift_orthographic(prep: Prepared, prior, cfg: ReconstructConfig) -> Reconstruction:
    """The paper's lift: orthographic windows, stitched with their depth offsets aligned."""
    T, T_pad, L = prep.num_frames, prep.padded, prior.layout.length
    pt, st, starts, y = prep.pt, prep.st, prep.starts, prep.y
    hyp = solve_snippets(prior, pt, y, prep.m, cfg, mom=prep.mom, st=st, weights0=prep.w0, outlier_prior=prep.rate)
    N, H = hyp.theta.shape
    ar = torch.arange(N)
    snip = hyp.snippet.reshape(N, H, L, NUM_JOINTS, 3)
    # compared at one metric scale, as they are blended below: a hypothesis that trades body
    # size for camera scale is not a different pose
    s_cmp = hyp.scale[ar, hyp.objective.argmax(1)].median()
    cam = camera_points(snip, hyp.theta, hyp.scale, hyp.offset, cfg.pitch, cfg.roll, at_scale=s_cmp)
    path = choose_hypotheses(hyp.objective, transition_costs(cam, starts, cfg.flip_weight))
    # one metric scale for the sequence (a body does not change size): each window keeps its
    # image, its snippet is resized by s_n / s_ref
    comp, w_path, th_path, s_n, off_path = (t[ar, path] for t in (hyp.component, hyp.inlier, hyp.theta,
                                                                 hyp.scale, hyp.offset))
    s_ref = s_n.median()
    kept = resolve_snippets(pt, st, hyp, path, y, cfg).reshape(N, L, NUM_JOINTS, 3)
    chosen = camera_points(kept, th_path, s_n, off_path, cfg.pitch, cfg.roll, at_scale=s_ref)
    z = align_depths(chosen, starts, cfg.align_depth)
    chosen = chosen.clone()
    chosen[..., 2] += z[:, None, None]
    var = torch.cat(map_parts(lambda p: chosen_point_variance(pt, st, comp[p], w_path[p], th_path[p], s_n[p],
                                                              off_path[p], cfg.sigma, cfg.pitch, cfg.roll),
                              window_parts(N, cfg.workers, y.device))).reshape(N, L, NUM_JOINTS)
    var = var * (s_n / s_ref)[:, None, None] ** 2
    joints, joint_var = blend(chosen, starts, T_pad, var)
    inlier, _ = blend(w_path.reshape(N, L, NUM_JOINTS), starts, T_pad)
    joints = joints - torch.tensor([0.0, 0.0, float(joints[:, 0, 2].mean())], dtype=joints.dtype)
    if prep.adapt:
        joints = rescale_bones(joints, prep.factors, prep.ref)
    detail = None
    if cfg.restore_detail:
        joints, detail = restore_image_detail(joints, prep.observed, prep.mask, inlier, float(s_ref),
                                              cfg.detail_band_s * prior.layout.fps)
    if cfg.smooth_s > 0:
        joints = gaussian_smooth(joints, cfg.smooth_s * prior.layout.fps)
    if cfg.depth_smooth_s > 0:  # depth is the prior's guess; x and y stay with the image
        z = gaussian_smooth(joints[..., 2:], cfg.depth_smooth_s * prior.layout.fps)
        joints = torch.cat([joints[..., :2], z], -1)
    if cfg.fix_bone_lengths:
        joints = fix_bone_lengths(joints[:T], joint_var[:T])
    contacts = None
    if cfg.ground_contact and T >= 3:
        up = world_to_camera_up(cfg.pitch, cfg.roll)
        joints, contacts = ground_contact(joints[:T], prior.layout.fps, cfg, up)
    obj = hyp.objective[ar, path]
    return Reconstruction(
        joints3d=joints[:T].float(), joint_std=joint_var[:T].sqrt().float(),
        theta=th_path, scale=torch.full_like(s_n, float(s_ref)), translation=off_path,
        window_starts=starts, component=comp,
        responsibilities=hyp.responsibilities[ar, path], inlier_prob=inlier[:T].float(),
        snippet_log_posterior=obj, log_posterior=float(obj.sum()), contacts=contacts,
        fps=float(prior.layout.fps), config=cfg, bone_factors=prep.factors.float(), detail=detail,
        camera=FittedCamera("orthographic", float(cfg.pitch), float(cfg.roll)))


def world_to_camera_up(pitch: float, roll: float) -> torch.Tensor:
    """``(3,)`` float64: the world's up direction in the camera frame of a camera tilted by
    ``pitch`` and ``roll`` (radians)."""
    from ..camera import world_to_camera

    return world_to_camera(torch.zeros((), dtype=torch.float64), pitch, roll)[:, 1]


def ground_contact(joints: torch.Tensor, fps: float, cfg: ReconstructConfig, up: torch.Tensor,
                   along_rays: bool = False):
    """Detect foot contacts, remove the rigid slip along the line of sight and (``fix_sliding``)
    the sliding of planted feet.

    With ``along_rays`` (a pinhole camera), the slip in depth is removed by scaling each frame
    about the camera centre to the corrected depth of its body (so its image stays fitted)
    instead of shifting it along the optical axis."""
    from .contact import detect_contacts, remove_slip
    from .footlock import lock_feet

    up = up.to(joints.dtype)
    contacts = detect_contacts(joints, fps, up=up, smooth_s=cfg.contact_speed_smooth,
                               hysteresis=cfg.contact_hysteresis)
    slip = remove_slip(joints, contacts, fps, up=up, smooth=cfg.contact_smooth, fix_sliding=cfg.fix_sliding,
                       slide_smooth=cfg.slide_smooth, slide_ridge=0.0)
    fixed = slip.joints
    if along_rays:
        depth = joints[..., 2].mean(1)                                   # (T,) the body's depth
        ratio = ((depth + slip.depth_offset.to(joints.dtype)) / depth).clamp_min(0.5)
        fixed = joints * ratio[:, None, None] + slip.slide_offset.to(joints.dtype)[:, None, :]
    if cfg.lock_feet:
        fixed = lock_feet(fixed, contacts, fps, up=up, blend=cfg.lock_blend)
    return fixed.to(joints.dtype), contacts
