"""The pinhole lift: per-window MAP snippets under a perspective camera, stitched with absolute
depth and expressed in a gravity-aligned world on the ground.

Stages, the data going one way:

1. the camera: the focal length and tilt the :class:`~motionprior.camera.PinholeCamera`
   leaves ``None`` are estimated for the sequence (:mod:`~motionprior.reconstruct.camera_search`);
2. :func:`solve_views`: each window seen through its virtual view, solved by the
   orthographic EM with the depth corrections of :mod:`~motionprior.camera.pinhole`;
3. :func:`assemble`: hypotheses in the camera frame at one body size
   (:mod:`~motionprior.reconstruct.perspective`), the sequence-level choice, blending, the
   post-processing along the rays, and the lens's height above the prior's floor.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ..camera.models import PinholeCamera
from ..camera.pinhole import WindowViews
from ..skeleton import NUM_JOINTS
from .bones import fix_bone_lengths
from .config import ReconstructConfig
from .contact import gaussian_smooth
from .exact import chosen_point_variance
from .image_detail import restore_image_detail
from .parallel import map_parts, window_parts
from .perspective import (along_rays, body_size, camera_tilt, fitted_camera, floor_heights, height_scale,
                          keep_in_front, window_points, world_up)
from .proportions import rescale_bones
from .result import Reconstruction
from .solver import Hypotheses, resolve_snippets, solve_snippets
from .stitch import blend, choose_hypotheses, transition_costs
from .windows import Prepared


@dataclass
class ViewSolve:
    """The per-window solve of a pinhole lift at one camera: its views and hypotheses."""

    views: WindowViews
    hyp: Hypotheses
    focal: float
    pitch: float
    roll: float


def solve_views(prep: Prepared, prior, cfg: ReconstructConfig, camera: PinholeCamera, focal: float,
                pitch: float, roll: float, windows: torch.Tensor | None = None) -> ViewSolve:
    """Every window's hypotheses under the camera ``(focal, pitch, roll)`` (``windows``: a
    subset of them, by index)."""
    y, m = prep.y, prep.m
    w0, rate = prep.w0, prep.rate
    if windows is not None:
        y, m = y[windows], m[windows]
        w0 = None if w0 is None else w0[windows]
        rate = None if rate is None else rate[windows]
    views = WindowViews.of(y, m, focal, camera.center, camera_tilt(pitch, roll), prior.layout.length)
    hyp = solve_snippets(prior, prep.pt, views.points, m, cfg, mom=prep.mom, st=prep.st, weights0=w0,
                         outlier_prior=rate, tilt=views.tilt, focal=focal)
    return ViewSolve(views, hyp, float(focal), float(pitch), float(roll))


def lift_pinhole(prep: Prepared, prior, cfg: ReconstructConfig, camera: PinholeCamera,
                 subject_height: float | None = None) -> Reconstruction:
    """:func:`~motionprior.reconstruct` with a pinhole camera, of prepared points."""
    from .camera_search import estimate_camera

    focal, pitch, roll, estimated = estimate_camera(prep, prior, cfg, camera)
    sol = solve_views(prep, prior, cfg, camera, focal, pitch, roll)
    return assemble(prep, prior, cfg, camera, sol, subject_height, estimated)


def assemble(prep: Prepared, prior, cfg: ReconstructConfig, camera: PinholeCamera, sol: ViewSolve,
             subject_height: float | None, estimated: tuple[str, ...]) -> Reconstruction:
    """The sequence from the windows' hypotheses (stage 3 of the module docstring)."""
    T, T_pad, L, fps = prep.num_frames, prep.padded, prior.layout.length, prior.layout.fps
    pt, st, starts, hyp, views = prep.pt, prep.st, prep.starts, sol.hyp, sol.views
    N, H = hyp.theta.shape
    ar = torch.arange(N)
    snip = hyp.snippet.reshape(N, H, L, NUM_JOINTS, 3)
    # compared at one body size, as they are blended: a hypothesis that trades size for depth
    # is not a different pose
    size = body_size(snip)                                                   # (N, H)
    ref = size[ar, hyp.objective.argmax(1)].median()
    cam = window_points(snip, hyp.theta, hyp.scale, hyp.offset, views) * (ref / size)[..., None, None, None]
    path = choose_hypotheses(hyp.objective, transition_costs(cam, starts, cfg.flip_weight))
    comp, w_path, th, s_n, off = (t[ar, path] for t in (hyp.component, hyp.inlier, hyp.theta, hyp.scale, hyp.offset))
    kept = resolve_snippets(pt, st, hyp, path, views.points, cfg, tilt=views.tilt).reshape(N, L, NUM_JOINTS, 3)
    b_n = body_size(kept)
    k = b_n.median() / b_n                       # one body size: each window scaled about the lens
    chosen = window_points(kept, th, s_n, off, views) * k[:, None, None, None]
    var = torch.cat(map_parts(lambda p: chosen_point_variance(pt, st, comp[p], w_path[p], th[p], s_n[p], off[p],
                                                              cfg.sigma, tilt=views.tilt[p]),
                              window_parts(N, cfg.workers, starts.device))).reshape(N, L, NUM_JOINTS)
    var = var * (k ** 2)[:, None, None]
    joints, joint_var = blend(chosen, starts, T_pad, var)
    inlier, _ = blend(w_path.reshape(N, L, NUM_JOINTS), starts, T_pad)
    up = world_up(sol.pitch, sol.roll)
    height = float((floor_heights(kept, th, s_n, off, views, up) * k).median())
    if prep.adapt:
        joints = rescale_bones(joints, prep.factors, prep.ref)
    joints = keep_in_front(joints)
    detail = None
    if cfg.restore_detail:
        joints, detail = restore_image_detail(joints, prep.observed, prep.mask, inlier, None,
                                              cfg.detail_band_s * fps, focal=sol.focal, center=camera.center)
    if cfg.smooth_s > 0:
        joints = gaussian_smooth(joints, cfg.smooth_s * fps)
    if cfg.depth_smooth_s > 0:  # the depths are the prior's and the scale's guess; the image stays
        joints = along_rays(joints, gaussian_smooth(joints[..., 2:], cfg.depth_smooth_s * fps)[..., 0])
    joints = joints[:T]
    if cfg.fix_bone_lengths:
        joints = fix_bone_lengths(joints, joint_var[:T])
    contacts = None
    if cfg.ground_contact and T >= 3:
        from .api import ground_contact

        joints, contacts = ground_contact(keep_in_front(joints), fps, cfg, up, along_rays=True)
    std = joint_var[:T].sqrt()
    if subject_height is not None:  # the size the user knows: scaled about the lens, the image kept
        g = height_scale(joints, subject_height)
        joints, height, std = joints * g, height * g, std * g
    joints = keep_in_front(joints)
    obj = hyp.objective[ar, path]
    return Reconstruction(
        joints3d=joints.float(), joint_std=std.float(),
        theta=th, scale=s_n / k, translation=off, window_starts=starts, component=comp,
        responsibilities=hyp.responsibilities[ar, path], inlier_prob=inlier[:T].float(),
        snippet_log_posterior=obj, log_posterior=float(obj.sum()), contacts=contacts,
        fps=float(fps), config=cfg, bone_factors=prep.factors.float(), detail=detail,
        camera=fitted_camera(camera, sol.focal, sol.pitch, sol.roll, height, estimated))
