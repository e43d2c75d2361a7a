"""Camera updates for a fixed snippet: closed-form scale and translation, a dense yaw search."""

from __future__ import annotations

import torch

from ..camera import tilt_matrix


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


def _yaw_parts(x: torch.Tensor, pitch, roll, tilt: torch.Tensor | None = None) -> torch.Tensor:
    """``(3, ..., P, 2)``: unit-scale projections ``a, b, g`` with ``q(theta) = cos a + sin b + g``
    (``tilt``: ``(3, 3)``, or ``(B, 3, 3)`` for ``x (B, P, 3)``, instead of ``pitch, roll``)."""
    T = tilt_matrix(pitch, roll, dtype=x.dtype, device=x.device) if tilt is None else tilt.to(x)
    T = T @ torch.diag(torch.tensor([1.0, -1.0, -1.0], dtype=x.dtype, device=x.device))
    A = torch.diag(torch.tensor([1.0, 0.0, 1.0], dtype=x.dtype, device=x.device))
    Bm = torch.tensor([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], dtype=x.dtype, device=x.device)
    E = torch.diag(torch.tensor([0.0, 1.0, 0.0], dtype=x.dtype, device=x.device))
    mats = torch.stack([(T @ A)[..., :2, :], (T @ Bm)[..., :2, :], (T @ E)[..., :2, :]])   # (3, [B,] 2, 3)
    if mats.dim() == 4:
        return torch.einsum("fbik,bpk->fbpi", mats, x)
    return torch.einsum("fik,...pk->f...pi", mats, x)


def refine_yaw(x: torch.Tensor, y: torch.Tensor, w: torch.Tensor, theta: torch.Tensor, half_width: float,
               steps: int = 33, pitch: float = 0.0, roll: float = 0.0, tilt: torch.Tensor | None = None):
    """The best yaw on a grid of ``steps`` values within ``+-half_width`` of ``theta``, each with
    its least-squares scale and offset; returns ``(theta (B,), scale (B,), offset (B, 2))``.

    The projection is ``cos(theta) a + sin(theta) b + g`` for fixed per-point vectors, so the
    weighted error of every candidate follows in closed form from nine weighted moments: the grid
    costs no more than one projection.

    Args:
        x: ``(B, P, 3)`` snippets, metres, world frame; y: ``(B, P, 2)`` pixels; w: ``(B, P)``.
        tilt: ``(3, 3)`` or ``(B, 3, 3)``, used instead of ``pitch, roll`` (a pinhole
            camera's per-window views).
    """
    parts = _yaw_parts(x, pitch, roll, tilt)                                    # (3, B, P, 2)
    wsum = w.sum(-1).clamp_min(1e-12)
    mean = lambda t: (w[..., None] * t).sum(-2) / wsum[..., None]           # (..., B, 2)
    yc = y - mean(y)[:, None]
    pc = parts - mean(parts)[:, :, None]
    wp = w[None, :, :, None] * pc
    cross = (wp * yc[None]).sum((-1, -2))                                  # (3, B)
    gram = torch.einsum("fbpi,gbpi->fgb", wp, pc)                          # (3, 3, B)
    deltas = torch.linspace(-half_width, half_width, steps, dtype=x.dtype, device=x.device)
    cand = theta[:, None] + deltas[None]                                   # (B, S)
    coef = torch.stack([torch.cos(cand), torch.sin(cand), torch.ones_like(cand)])   # (3, B, S)
    num = (coef * cross[:, :, None]).sum(0)
    den = torch.einsum("fbs,fgb,gbs->bs", coef, gram, coef).clamp_min(1e-12)
    gain = torch.where(num > 0, num * num / den, torch.zeros_like(num))     # error drop vs s = 0
    best = gain.argmax(1)
    ar = torch.arange(len(best), device=x.device)
    th, c = cand[ar, best], coef[:, ar, best]                              # (B,), (3, B)
    s = (num[ar, best] / den[ar, best]).clamp_min(1e-6)
    qm = (c[:, :, None] * mean(parts)).sum(0)                              # (B, 2)
    return th, s, mean(y) - s[:, None] * qm
