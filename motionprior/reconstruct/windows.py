"""The first stage of a lift, shared by every camera: the 2D points screened for outliers,
matched to the prior's proportions, and cut into overlapping windows of a snippet's length."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ..skeleton import NUM_JOINTS
from .config import ReconstructConfig
from .outliers import temporal_outliers
from .posterior import derived, prior_tensors
from .proportions import MIN_FRAMES, bone_factors, prior_bone_lengths, rescale_bones


def outlier_priors(confidence: torch.Tensor, cfg: ReconstructConfig) -> torch.Tensor | None:
    """Each point's prior outlier probability ``(T, J)`` from its confidence ``(T, J)``.

    A point of confidence ``c`` is an inlier with prior probability ``c * (1 - outlier_rate)``,
    so a detector's unsure point is given up more readily when the motion disagrees with it,
    yet counts in full when it agrees (the inlier probability is the posterior's). ``None``
    (the scalar ``outlier_rate`` everywhere) where every confidence is 0 or 1, or without the
    outlier process (``robust=False`` or ``outlier_rate=0``: confidence is then a mask only).
    """
    if not cfg.robust or cfg.outlier_rate <= 0 or bool(((confidence == 0) | (confidence == 1)).all()):
        return None
    return torch.where(confidence > 0, 1.0 - confidence * (1.0 - cfg.outlier_rate),
                       torch.full_like(confidence, cfg.outlier_rate))


def window_starts(num_frames: int, length: int, stride: int) -> torch.Tensor:
    """Starts of the snippets: every ``stride`` frames, plus one ending at the last frame."""
    if num_frames <= length:
        return torch.zeros(1, dtype=torch.long)
    starts = list(range(0, num_frames - length + 1, stride))
    if starts[-1] != num_frames - length:
        starts.append(num_frames - length)
    return torch.tensor(starts)


def windowed(x: torch.Tensor, starts: torch.Tensor, length: int) -> torch.Tensor:
    """Per-frame values ``(T, J, ...)`` as windows ``(N, L*J, ...)`` starting at ``starts (N,)``."""
    idx = starts[:, None] + torch.arange(length)[None]                  # (N, L)
    return x[idx].reshape(len(starts), -1, *x.shape[2:])


def cut_windows(points: torch.Tensor, mask: torch.Tensor, length: int, stride: int):
    """Cut ``(T, J, 2)`` points and their ``(T, J)`` mask into overlapping windows.

    Returns:
        ``(starts (N,), y (N, L*J, 2), mask (N, L*J))``; missing points of ``y`` are 0.
    """
    starts = window_starts(points.shape[0], length, stride)
    m, y = windowed(mask, starts, length), windowed(points, starts, length)
    return starts, torch.where(m[..., None], y, torch.zeros_like(y)), m


@dataclass
class Prepared:
    """Validated points at the prior's rate, made ready for the per-window solves.

    Attributes:
        num_frames: ``T``, the input's frames; padded: ``T_pad >= L`` (a short input padded
            with missing frames).
        points: ``(T_pad, J, 2)`` pixels, rescaled to the prior's proportions (``adapt``).
        observed: ``(T_pad, J, 2)`` the points as given; mask ``(T_pad, J)`` observed;
            screened: ``mask`` less the temporal outliers.
        factors, ref: the bone factors and reference lengths of the proportion match
            (:mod:`~motionprior.reconstruct.proportions`); adapt: whether it was made.
        starts ``(N,)``, y ``(N, L*J, 2)``, m ``(N, L*J)``: the windows; w0 their first inlier
            weights (``None``: the mask); rate ``(N, L*J)`` outlier priors or ``None``.
        pt, mom, st: the prior's tensors for the solves.
    """

    num_frames: int
    padded: int
    points: torch.Tensor
    observed: torch.Tensor
    mask: torch.Tensor
    screened: torch.Tensor
    factors: torch.Tensor
    ref: torch.Tensor | None
    adapt: bool
    starts: torch.Tensor
    y: torch.Tensor
    m: torch.Tensor
    w0: torch.Tensor | None
    rate: torch.Tensor | None
    pt: object
    mom: object
    st: object


def prepare(pts: torch.Tensor, mask: torch.Tensor, conf: torch.Tensor | None, prior,
            cfg: ReconstructConfig) -> Prepared:
    """Pad, screen, match proportions and cut windows (the stage before any solve)."""
    T = pts.shape[0]
    L = prior.layout.length
    T_pad = max(T, L)
    if T_pad > T:  # too short for one snippet: the missing frames are left to the prior
        pts = torch.cat([pts, torch.full((T_pad - T, NUM_JOINTS, 2), float("nan"), dtype=pts.dtype)])
        mask = torch.cat([mask, torch.zeros(T_pad - T, NUM_JOINTS, dtype=torch.bool)])
        conf = None if conf is None else torch.cat([conf, torch.zeros(T_pad - T, NUM_JOINTS, dtype=conf.dtype)])
    pt, mom, st = prior_tensors(prior, cfg.exact_dim)
    observed = pts
    screened = mask
    if cfg.robust and cfg.outlier_screen > 0:
        screened = mask & ~temporal_outliers(pts, mask, cfg.outlier_screen)
    factors = torch.ones(NUM_JOINTS, dtype=torch.float64)
    ref = None
    adapt = cfg.adapt_proportions and T >= MIN_FRAMES
    if adapt:
        factors, ref = bone_factors(pts, screened, derived(prior, "bone_lengths", prior_bone_lengths),
                                    quantile=cfg.proportion_quantile, max_factor=cfg.max_bone_factor,
                                    tolerance=cfg.proportion_tolerance, noise=cfg.sigma)
        seen = torch.where(mask[..., None], pts, torch.full_like(pts, float("nan")))
        pts = rescale_bones(seen, 1.0 / factors, ref, anchors=screened)  # suspects drag no child
    starts, y, m = cut_windows(pts, mask, L, cfg.stride)
    w0 = None if screened is mask else cut_windows(pts, screened, L, cfg.stride)[2]
    rate = None if conf is None else outlier_priors(conf, cfg)
    if rate is not None:
        rate = windowed(rate, starts, L)
    return Prepared(T, T_pad, pts, observed, mask, screened, factors, ref, adapt, starts, y, m, w0, rate,
                    pt, mom, st)
