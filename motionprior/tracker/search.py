"""A discrete search over limb angles before the gradient fit (beyond the paper).

The patch fit follows a limb only while its start is within the basin of the image term; an
arm swung over the head between two frames, or blurred by a fast sweep, is out of it. Before
the fit, every limb (upper segment, lower segment and its end) is tried at a grid of angle
offsets ``(d_upper, d_lower)`` from the predicted start, at the coarsest pyramid level, and
the best is kept where it beats the start by a margin. A candidate is scored by its three
patches' robust residual against their templates (visible pixels only, under the support
maps of the rest of the body at the start) plus the prediction terms of its points, the same
quantities :func:`~motionprior.tracker.fit.image_energy` and
:func:`~motionprior.tracker.fit.prior_energy` sum. Limbs that were poorly visible are left to
the fit and the 3D prediction: their templates say little.

Shapes: ``N`` candidates, ``Q = 14`` parts, ``(h, w)`` template pixels, ``J = 20`` points.
"""

from __future__ import annotations

import math

import torch

from ..body_parts import PART_NAMES
from .appearance import inside_image, level_affines, sample_parts, template_grid
from .body import ANGLES, LIMB_SEGMENTS, BodyConstants, body_points, part_affines
from .config import TrackerConfig
from .fit import Prediction, _robust_residual, patch_area, prediction_energy
from .support import coverage, uncovered

#: For every limb, the indices of its three parts (upper, lower, end) in ``PART_NAMES`` order.
LIMB_PARTS = tuple(tuple(PART_NAMES.index(LIMB_SEGMENTS[3 * k + i][0]) for i in range(3)) for k in range(4))


def candidate_offsets(step_deg: float, steps: int, dtype=torch.float32) -> torch.Tensor:
    """``(N, 2)`` angle offsets ``(d_upper, d_lower)``, radians, on a ``(2 steps + 1)^2`` grid;
    row 0 is ``(0, 0)``."""
    a = torch.arange(-steps, steps + 1, dtype=dtype) * math.radians(step_deg)
    grid = torch.cartesian_prod(a, a)
    zero = (grid == 0).all(1)
    return torch.cat([grid[zero], grid[~zero]])


def limb_candidates(params: torch.Tensor, limb: int, offsets: torch.Tensor) -> torch.Tensor:
    """``(N, 34)`` copies of ``params (34,)`` with limb ``limb``'s segment angles offset: the
    upper segment by ``offsets[:, 0]``, the lower one and its end by ``offsets[:, 1]``."""
    cand = params.expand(offsets.shape[0], -1).clone()
    upper, lower, end = ANGLES[2 + 3 * limb: 5 + 3 * limb]  # after the torso's and the head's
    cand[:, upper] += offsets[:, 0]
    cand[:, lower] += offsets[:, 1]
    cand[:, end] += offsets[:, 1]
    return cand


def chain_energy(cand: torch.Tensor, parts: tuple[int, ...], const: BodyConstants, image: torch.Tensor,
                 template: torch.Tensor, known: torch.Tensor, cover: torch.Tensor, nearer: torch.Tensor,
                 cfg: TrackerConfig, level: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Image term of the parts ``parts`` of candidates ``cand (N, 34)`` at one level.

    Args:
        cover: ``(Qc, 2, 3)`` full-resolution part maps of the rest of the body at the start;
            nearer: ``(Qc, k)`` 1 where cover part ``c`` is nearer than part ``parts[i]``.

    Returns:
        ``(N,)`` energy (as :func:`~motionprior.tracker.fit.image_energy` sums it over these
        parts) and ``(N,)`` the share of their template pixels inside the image.
    """
    size = cfg.template_size
    N, k = cand.shape[0], len(parts)
    A = part_affines(cand, const, size)[:, list(parts)]                    # (N, k, 2, 3)
    A_lv = level_affines(A.reshape(N * k, 2, 3), level)
    app = sample_parts(image, A_lv, size)                                   # (N k, C, h, w)
    tmpl = template[list(parts)].repeat(N, 1, 1, 1)
    rho = _robust_residual(app, tmpl, cfg).reshape(N, k, *size)
    inside = inside_image(A_lv, size, image.shape[-2:]).reshape(N, k, *size)
    vis = inside
    if cover.shape[0] > 0:  # visible where no nearer part of the rest of the body covers
        xy = torch.einsum("nqij,hwj->nqhwi", A, template_grid(size, A.dtype))
        cov = coverage(cover, size, xy, cfg.edge) * nearer[:, None, :, None, None]   # (Qc, N, k, h, w)
        vis = vis * uncovered(cov)
    kn = known[list(parts)]
    w = kn * vis
    area = patch_area(A, size)                                              # (N, k)
    # the mean residual of the visible pixels, as if all were seen: hiding is no way to a lower score
    mean_rho = (w * rho).sum((-2, -1)) / w.sum((-2, -1)).clamp_min(1e-6)
    return (area * kn.mean((-2, -1)) * mean_rho).sum(1), inside.mean((1, 2, 3))


def search_limbs(params: torch.Tensor, const: BodyConstants, image: torch.Tensor, template: torch.Tensor,
                 known: torch.Tensor, depth: torch.Tensor, part_visibility: torch.Tensor,
                 predictions: list[Prediction], cfg: TrackerConfig, level: int) -> torch.Tensor:
    """The start ``params (34,)`` with each limb moved to its best angle offsets.

    Args:
        image: ``(C, H_l, W_l)`` the frame at pyramid ``level``; template, known: the bank's
            ``(Q, C, h, w)`` and ``(Q, h, w)`` at that level.
        depth: ``(Q,)`` the parts' depth order (smaller is nearer).
        part_visibility: ``(Q,)`` each part's visibility in the previous frame; a limb whose
            upper or lower segment was below ``cfg.limb_search_visibility`` is not searched.
        predictions: the frame's point predictions (motion, 3D feedback, detections).

    Returns:
        ``(34,)`` parameters (a new tensor).
    """
    out = params.clone()
    if cfg.limb_search_steps <= 0:
        return out
    offsets = candidate_offsets(cfg.limb_search_deg, cfg.limb_search_steps, params.dtype)
    with torch.no_grad():
        A_start = part_affines(params, const, cfg.template_size)            # (Q, 2, 3)
        for limb, parts in enumerate(LIMB_PARTS[:4 if cfg.limb_search_legs else 2]):
            if float(part_visibility[list(parts[:2])].min()) < cfg.limb_search_visibility:
                continue
            others = [q for q in range(len(PART_NAMES)) if q not in parts]
            nearer = (depth[others][:, None] < depth[list(parts)][None, :]).to(params.dtype)
            cand = limb_candidates(out, limb, offsets)
            e_img, inside = chain_energy(cand, parts, const, image, template, known, A_start[others], nearer, cfg, level)
            e = e_img + prediction_energy(body_points(cand, const), predictions)
            e = torch.where(inside >= 0.9 * inside[0], e, torch.full_like(e, math.inf))  # no escaping the image
            best = int(e.argmin())
            if best != 0 and float(e[best]) < float(e[0]) - cfg.limb_search_margin * abs(float(e_img[0])):
                out = cand[best]
    return out
