"""Autograd MAP: the full objective of eq. (2) (mixture logsumexp plus the robust likelihood),
optimised over snippets, yaw, scale and translation, batched over all snippets."""

from __future__ import annotations

import torch

from .config import ReconstructConfig


def refine_map(prior, x: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor,
               y: torch.Tensor, mask: torch.Tensor, out_std: torch.Tensor, cfg: ReconstructConfig,
               steps: int, rate: torch.Tensor | None = None, tilt: torch.Tensor | None = None):
    """Adam on ``-(log p(y | x, camera) + log p(x))`` for every batch element at once.

    Args:
        x: ``(B, P, 3)`` initial snippets (world canonical frame, metres).
        theta, scale: ``(B,)``; offset: ``(B, 2)``; y: ``(B, P, 2)``; mask: ``(B, P)``.
        out_std: ``(B,)`` outlier std, pixels; rate: ``(B, P)`` per-point outlier priors
            (``cfg.outlier_rate`` when ``None``); tilt: ``(B, 3, 3)`` per-element camera tilts
            (default: the config's ``pitch, roll``).

    Returns:
        ``(x, theta, scale, offset, objective (B,))`` after ``steps`` steps, detached.
    """
    from .solver import objective

    x = x.detach().clone().requires_grad_(True)
    th = theta.detach().clone().requires_grad_(True)
    log_s = scale.detach().log().clone().requires_grad_(True)
    v = offset.detach().clone().requires_grad_(True)
    # one step size in natural units: metres for x, radians for theta, log-scale, pixels for v
    opt = torch.optim.Adam([
        {"params": [x], "lr": cfg.refine_lr * 0.1},
        {"params": [th, log_s], "lr": cfg.refine_lr},
        {"params": [v], "lr": cfg.refine_lr * 100.0},
    ])
    for _ in range(steps):
        opt.zero_grad()
        loss = -objective(prior, x, y, mask, th, log_s.exp(), v, cfg, out_std, rate, tilt=tilt).sum()
        loss.backward()
        opt.step()
    with torch.no_grad():
        obj = objective(prior, x, y, mask, th, log_s.exp(), v, cfg, out_std, rate, tilt=tilt)
    return x.detach(), th.detach(), log_s.exp().detach(), v.detach(), obj
