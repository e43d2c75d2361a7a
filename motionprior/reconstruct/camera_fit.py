"""Camera updates for a fixed snippet: closed-form scale and translation, a local yaw search."""

from __future__ import annotations

import torch

from ..camera import project


def fit_scale_offset(q: torch.Tensor, y: torch.Tensor, w: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Weighted least squares ``y ~ s q + v``.

    Args:
        q: ``(..., P, 2)`` unit-scale projections (metres).
        y: ``(..., P, 2)`` pixels.
        w: ``(..., P)`` weights.

    Returns:
        ``(s (...), v (..., 2))``; ``s`` is kept positive.
    """
    wsum = w.sum(-1).clamp_min(1e-12)
    qm = (w[..., None] * q).sum(-2) / wsum[..., None]
    ym = (w[..., None] * y).sum(-2) / wsum[..., None]
    qc, yc = q - qm[..., None, :], y - ym[..., None, :]
    num = (w[..., None] * qc * yc).sum((-1, -2))
    den = (w[..., None] * qc * qc).sum((-1, -2)).clamp_min(1e-12)
    s = (num / den).clamp_min(1e-6)
    return s, ym - s[..., None] * qm


def weighted_sq_error(x: torch.Tensor, y: torch.Tensor, w: torch.Tensor, theta, scale, offset, pitch, roll):
    """``sum_p w_p |y_p - R(x_p)|^2`` for snippets ``x (..., P, 3)``."""
    r = y - project(x, theta, scale, offset, pitch, roll)
    return (w * (r * r).sum(-1)).sum(-1)


def refine_yaw(x: torch.Tensor, y: torch.Tensor, w: torch.Tensor, theta: torch.Tensor, half_width: float,
               steps: int = 9, pitch: float = 0.0, roll: float = 0.0):
    """Search yaw on a grid of ``steps`` values within ``+-half_width`` of ``theta``, with the best
    scale and offset for each; returns ``(theta, scale, offset)``, each batch ``(B,)``/``(B, 2)``.

    Args:
        x: ``(B, P, 3)`` snippets, world frame; y: ``(B, P, 2)``; w: ``(B, P)``.
    """
    deltas = torch.linspace(-half_width, half_width, steps, dtype=x.dtype, device=x.device)
    cand = theta[:, None] + deltas[None]                                   # (B, S)
    unit = torch.ones_like(cand)
    q = project(x[:, None], cand, unit, torch.zeros(*cand.shape, 2, dtype=x.dtype, device=x.device), pitch, roll)
    s, v = fit_scale_offset(q, y[:, None], w[:, None])
    err = weighted_sq_error(x[:, None], y[:, None], w[:, None], cand, s, v, pitch, roll)
    best = err.argmin(1)
    pick = lambda t: t.gather(1, best[:, None]).squeeze(1)
    return pick(cand), pick(s), v[torch.arange(len(best)), best]
