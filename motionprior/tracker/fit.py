"""Fitting the patch model to one frame: robust image term, support maps, predictions.

The objective of parameters ``p`` at one pyramid level is

    E(p) = sum_parts area_q * mean_x [ b_q(x) * vis_q(x; p) * rho((I(A_q(p) x) - T_q(x)) / noise) ]
           + sum_j c_j |x_j(p) - xhat_j|^2 / (2 s_j^2)          (the predictions)
           + length and shape terms,

with ``rho`` kornia's Geman-McClure loss, ``T_q`` the part's multi-frame template and
``b_q`` how well it is known, ``vis_q`` the support map and ``area_q`` the part's image area,
so every image pixel counts about once. All parts are fitted together by L-BFGS
(:mod:`~motionprior.tracker.lbfgs`), coarse to fine.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import torch
from kornia.losses import geman_mcclure_loss

from .appearance import TemplateBank, inside_image, level_affines, sample_parts
from .body import BodyConstants, body_points, parameter_scale, part_affines
from .config import TrackerConfig
from .lbfgs import minimize
from .support import occlusion, part_coverage, support_maps


@dataclass
class Prediction:
    """Where the points should be in the next frame, from motion or the 3D estimate.

    Attributes:
        points: ``(J, 2)`` pixels (NaN: no prediction for that point).
        sigma: ``(J,)`` pixels, the spread of each.
        weight: overall weight of the term.
        robust: ``None`` for the quadratic penalty ``d^2 / (2 s^2)``; else the Cauchy penalty
            ``c^2 log(1 + d^2 / (2 c^2 s^2))`` with ``c = robust``: quadratic within about
            ``c`` sigmas, so a wrong prediction cannot drag a point far from its image evidence.
    """

    points: torch.Tensor
    sigma: torch.Tensor
    weight: float
    robust: float | None = None

    @functools.cached_property
    def terms(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(index (n,), points (n, 2), 2 sigma^2 (n,))`` of the predicted points (computed once:
        the fit evaluates the prediction terms many times per frame)."""
        ok = torch.isfinite(self.points).all(-1)
        return ok.nonzero().flatten(), self.points[ok], 2 * self.sigma[ok] ** 2


@dataclass
class FrameFit:
    """The fit of one frame.

    Attributes:
        params: ``(34,)`` body parameters.
        points: ``(J, 2)`` pixels.
        visibility: ``(Q,)`` mean support (and in-image share) of every part.
        residual: ``(Q,)`` mean robust residual per visible template pixel and channel.
        appearance, support: per level, ``(Q, C, h, w)`` warped appearance and ``(Q, h, w)``
            visibility at the fitted parameters (for the template update).
    """

    params: torch.Tensor
    points: torch.Tensor
    visibility: torch.Tensor
    residual: torch.Tensor
    appearance: list[torch.Tensor]
    support: list[torch.Tensor]


def visibility(params, const: BodyConstants, image_hw, depth, cfg: TrackerConfig, level: int) -> torch.Tensor:
    """``(Q, h, w)``: support map times the share inside the image, at one level."""
    A = level_affines(part_affines(params, const, cfg.template_size), level)
    inside = inside_image(A, cfg.template_size, image_hw)
    return support_maps(A, cfg.template_size, depth, cfg.edge) * inside if cfg.support_maps else inside


def _robust_residual(app, template, cfg: TrackerConfig) -> torch.Tensor:
    """``(Q, h, w)`` Geman-McClure residual of the warped appearance against the templates."""
    return geman_mcclure_loss(app / cfg.noise, template / cfg.noise).mean(1)


def order_scores(params, const: BodyConstants, image, template, known, orders: torch.Tensor, cfg: TrackerConfig,
                 level: int) -> torch.Tensor:
    """``(O,)`` mean robust residual per visible template pixel under each depth order ``(O, Q)``.

    The image is sampled and the parts' coverage computed once; only the occlusion depends on
    the order. The mean, not the sum, so that hiding a part is not a way to a lower score.
    """
    size = cfg.template_size
    A = level_affines(part_affines(params, const, size), level)
    rho = _robust_residual(sample_parts(image, A, size), template, cfg)
    inside = inside_image(A, size, image.shape[-2:])
    cov = part_coverage(A, size, cfg.edge)
    scores = []
    for d in orders:
        vis = occlusion(cov, d) * inside
        w = known * vis
        res = (w * rho).sum((1, 2)) / w.sum((1, 2)).clamp_min(1e-6)
        seen = vis.sum((1, 2))
        scores.append((res * seen).sum() / seen.sum().clamp_min(1e-6))
    return torch.stack(scores)


def image_energy(params, const: BodyConstants, image, template, known, depth, cfg: TrackerConfig,
                 level: int, with_details: bool = False, vis: torch.Tensor | None = None,
                 points: torch.Tensor | None = None):
    """The image term of one level (see the module docstring) and, optionally, its parts.

    ``vis`` (``(Q, h, w)``, from :func:`visibility`) is computed at ``params`` when not given;
    ``points`` are the parameters' body points, when the caller has them.
    """
    size = cfg.template_size
    A = level_affines(part_affines(params, const, size, points), level)
    app = sample_parts(image, A, size)                                     # (Q, C, h, w)
    if vis is None:
        vis = visibility(params, const, image.shape[-2:], depth, cfg, level)
    w = known * vis
    rho = _robust_residual(app, template, cfg)
    area = patch_area(A.detach(), size)
    e = (area * (w * rho).mean((1, 2))).sum()
    if not with_details:
        return e
    seen = (w.sum((1, 2))).clamp_min(1e-6)
    return e, app, vis, (w * rho).sum((1, 2)) / seen, vis.mean((1, 2))


def patch_area(affines: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """``(...)`` image area of patches with template-to-image maps ``affines (..., 2, 3)``, px^2."""
    A = affines
    return (A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]).abs() * size[0] * size[1]


def prediction_energy(points: torch.Tensor, predictions: list[Prediction]) -> torch.Tensor:
    """The prediction terms of :func:`prior_energy` for body points ``(..., J, 2)``: ``(...)``."""
    e = points.new_zeros(points.shape[:-2])
    for pred in predictions:
        if pred.weight <= 0:
            continue
        idx, target, denom = pred.terms
        if len(idx) == 0:
            continue
        d = points[..., idx, :] - target
        q = (d * d).sum(-1) / denom
        if pred.robust is not None:
            c2 = pred.robust ** 2
            q = c2 * torch.log1p(q / c2)
        e = e + pred.weight * q.sum(-1)
    return e


def prior_energy(params, const: BodyConstants, init_params, predictions: list[Prediction], cfg: TrackerConfig,
                 points: torch.Tensor | None = None):
    """Prediction, segment-length and shape terms."""
    pts = body_points(params, const) if points is None else points
    e = prediction_energy(pts, predictions)
    idx, low, high = const.length_bounds(cfg.length_slack)
    ln = params[..., idx]
    out = ln - ln.clamp(low.to(ln), high.to(ln))  # beyond [0.1, slack] x the initial length
    e = e + (out * out).sum()
    if cfg.shape_weight > 0:
        d = params[6:10] - init_params[6:10]
        e = e + cfg.shape_weight * (d * d).sum()
    return e


def fit_frame(pyramid: list[torch.Tensor], bank: TemplateBank, const: BodyConstants, start: torch.Tensor,
              init_params: torch.Tensor, depth: torch.Tensor, predictions: list[Prediction],
              cfg: TrackerConfig) -> FrameFit:
    """Fit the body parameters to one frame, coarse to fine.

    Args:
        pyramid: per level, ``(C, H_l, W_l)`` float image (level 0 full resolution).
        bank: the parts' templates.
        const: body constants; start: ``(34,)`` starting parameters; init_params: the first
            frame's parameters (for the shape term).
        depth: ``(Q,)`` the parts' depth order (smaller is nearer).
        predictions: point predictions (motion, 3D feedback).
    """
    scale = parameter_scale(const).to(start)
    x = np.zeros(start.shape[-1])
    levels = min(cfg.levels, len(pyramid))
    for level in reversed(range(levels)):
        tmpl, known = bank.template(level), bank.weight(level)
        image = pyramid[level]
        with torch.no_grad():  # the support maps change little within a frame
            vis = visibility(start + torch.as_tensor(x).to(start) * scale, const, image.shape[-2:], depth, cfg, level)

        def objective(x_np: np.ndarray) -> tuple[float, np.ndarray]:
            z = torch.as_tensor(x_np).to(start).requires_grad_()
            p = start + z * scale
            pts = body_points(p, const)  # shared by both terms
            e = image_energy(p, const, image, tmpl, known, depth, cfg, level, vis=vis, points=pts) + prior_energy(
                p, const, init_params, predictions, cfg, points=pts)
            e.backward()
            return float(e.detach()), z.grad.double().numpy()

        x = minimize(objective, x, cfg.iterations, tolerance_grad=1e-5, tolerance_change=1e-7)
    return evaluate_frame(pyramid, bank, const, start + torch.as_tensor(x).to(start) * scale, depth, cfg)


def frame_energy(pyramid, bank: TemplateBank, const: BodyConstants, params: torch.Tensor, init_params: torch.Tensor,
                 depth: torch.Tensor, predictions: list[Prediction], cfg: TrackerConfig) -> float:
    """The objective of :func:`fit_frame` at ``params`` on the finest level (to compare fits)."""
    with torch.no_grad():
        return float(image_energy(params, const, pyramid[0], bank.template(0), bank.weight(0), depth, cfg, 0)
                     + prior_energy(params, const, init_params, predictions, cfg))


def evaluate_frame(pyramid, bank, const: BodyConstants, params: torch.Tensor, depth: torch.Tensor,
                   cfg: TrackerConfig) -> FrameFit:
    """The :class:`FrameFit` of fixed parameters: appearance and support at every level."""
    with torch.no_grad():
        apps, sups = [], []
        res = vis = None
        for level in range(len(pyramid)):
            _, app, sup, r, v = image_energy(params, const, pyramid[level], bank.template(level), bank.weight(level),
                                             depth, cfg, level, with_details=True)
            apps.append(app)
            sups.append(sup)
            if level == 0:
                res, vis = r, v
    return FrameFit(params, body_points(params, const), vis, res, apps, sups)
