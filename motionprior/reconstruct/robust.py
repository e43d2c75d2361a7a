"""The two noise processes of the likelihood: Gaussian inliers and a broad outlier density."""

from __future__ import annotations

import math

import torch


def body_size(y: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Diagonal of the bounding box of the observed points, pixels: ``(B, P, 2), (B, P) -> (B,)``."""
    big = torch.finfo(y.dtype).max
    lo = torch.where(mask[..., None], y, torch.full_like(y, big)).amin(1)
    hi = torch.where(mask[..., None], y, torch.full_like(y, -big)).amax(1)
    return (hi - lo).norm(dim=-1).clamp_min(1.0)


def point_log_likelihood(resid: torch.Tensor, sigma: float, outlier_rate: float | torch.Tensor,
                         outlier_std: torch.Tensor | None,
                         extra_var: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Log-likelihood and inlier probability of 2D residuals.

    Args:
        resid: ``(..., P, 2)`` pixels.
        sigma: inlier std, pixels.
        outlier_rate: prior outlier probability, a float or ``(..., P)`` per point (in [0, 1));
            0 (or ``outlier_std=None``) is Gaussian only.
        outlier_std: ``(...)`` std of the broad outlier Gaussian, pixels.
        extra_var: ``(..., P)`` inlier variance beyond ``sigma^2`` (the prior's leftover), px^2.

    Returns:
        ``(log_lik (..., P), inlier_prob (..., P))``.
    """
    sq = (resid * resid).sum(-1)
    var = sigma ** 2 if extra_var is None else sigma ** 2 + extra_var
    log_in = -0.5 * sq / var - torch.log(2 * math.pi * torch.as_tensor(var, dtype=sq.dtype))
    if outlier_std is None or (not torch.is_tensor(outlier_rate) and outlier_rate <= 0):
        return log_in, torch.ones_like(log_in)
    so = outlier_std[..., None]
    log_out = -0.5 * sq / so ** 2 - torch.log(2 * math.pi * so ** 2)
    rate = torch.as_tensor(outlier_rate, dtype=sq.dtype)
    a = log_in + torch.log1p(-rate)
    b = log_out + torch.log(rate)
    total = torch.logaddexp(a, b)
    return total, torch.exp(a - total)
