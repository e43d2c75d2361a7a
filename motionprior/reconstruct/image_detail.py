"""Give the lift back the 2D detail that the snippet prior smooths over.

The MAP snippet lives in the prior's leading directions, so it reproduces the image only up
to a residual: bones that another rig or detector places differently, and fine motion the
mixture cannot express. A per-frame lifter copies that detail from the 2D; a Bayesian lift
rightly does not when the 2D is noisy, but loses it when the 2D is clean.

Here the residual in the image is split into a slow band (Gaussian, ``band`` frames) and the
rest, and each band is added back to the camera-frame ``x, y`` with its Wiener gain
``1 - noise / variance``. The input's noise level is measured from its own second differences
(:func:`input_noise_level`), so clean 2D gets its detail back and noisy 2D keeps the prior's
smoothness. Depth is left to the prior.

Shapes: ``T`` frames, ``J`` body points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from .contact import gaussian_kernel, gaussian_smooth


def input_noise_level(points: torch.Tensor, mask: torch.Tensor) -> float:
    """Robust noise level of 2D tracks, pixels (std per coordinate).

    For white noise of std ``sigma`` a second difference has std ``sqrt(6) sigma``; the median
    absolute deviation of the second differences of fully observed triples estimates it.
    Genuine motion adds a little (about 0.1 px for mocap at 30 fps and 150 px/m).

    Args:
        points: ``(T, J, 2)`` pixels; mask: ``(T, J)`` bool, observed.

    Returns:
        The noise std in pixels, or ``inf`` when no point is seen in three frames running.

    Example:
        >>> import torch
        >>> t = torch.linspace(0, 1, 100)[:, None, None].expand(100, 20, 2)
        >>> noisy = 50 * t + 2.0 * torch.randn(100, 20, 2, generator=torch.Generator().manual_seed(0))
        >>> round(input_noise_level(noisy, torch.ones(100, 20, dtype=torch.bool)))
        2
    """
    m3 = mask[2:] & mask[1:-1] & mask[:-2]
    p = points.to(torch.float64)
    d2 = (p[2:] - 2 * p[1:-1] + p[:-2])[m3]
    if d2.numel() == 0:
        return math.inf
    return float(1.4826 * (d2 - d2.median(0).values).abs().median() / math.sqrt(6.0))


@dataclass(frozen=True)
class DetailGains:
    """What :func:`restore_image_detail` measured and applied.

    Attributes:
        noise_px: the input's noise level (:func:`input_noise_level`), pixels.
        slow, fast: the Wiener gains of the slow and the fast band of the residual, in [0, 1].
    """

    noise_px: float
    slow: float
    fast: float


def restore_image_detail(joints: torch.Tensor, points: torch.Tensor, mask: torch.Tensor,
                         inlier: torch.Tensor, scale: float | None, band: float = 4.0, *,
                         focal: float | None = None, center=None) -> tuple[torch.Tensor, DetailGains]:
    """Add back the image residual of a lift, band by band, as far as the input's noise allows.

    Args:
        joints: ``(T, J, 3)`` metres, camera frame (x right, y down, z away).
        points: ``(T, J, 2)`` the 2D it was lifted from, pixels; mask: ``(T, J)`` bool, observed.
        inlier: ``(T, J)`` inlier probability of every point; points under 0.5 count as unseen.
        scale: pixels per metre of the lift (an orthographic camera).
        band: std of the Gaussian that separates the slow band, frames.
        focal, center: a pinhole camera's focal length and principal point, pixels, instead of
            ``scale``: the joints are projected in perspective, and a point's residual is
            given back at its own depth (``z / f`` metres per pixel, so its image moves by the
            residual and its depth stays).

    Returns:
        ``(joints (T, J, 3), DetailGains)``: only ``x, y`` change. The slow band is spread over
        unseen points from their seen neighbours in time; the fast band only touches seen ones.

    Example:
        >>> import torch
        >>> from motionprior.reconstruct.image_detail import restore_image_detail
        >>> T = 60
        >>> t = torch.arange(T, dtype=torch.float64)[:, None, None]
        >>> truth = torch.randn(20, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(1)) + 0.1 * torch.sin(t / 10)
        >>> points = 100.0 * truth[..., :2] + 320.0
        >>> lifted = truth.clone(); lifted[..., :2] += 0.01 * torch.sin(t / 5 + torch.arange(20.0)[:, None])
        >>> seen = torch.ones(T, 20, dtype=torch.bool)
        >>> out, gains = restore_image_detail(lifted, points, seen, seen.double(), 100.0)
        >>> bool((out[..., :2] - truth[..., :2]).abs().max() < (lifted[..., :2] - truth[..., :2]).abs().max())
        True
    """
    dt = joints.dtype
    seen = mask & (inlier > 0.5)
    w = seen.to(dt)[..., None]
    obs = torch.where(mask[..., None], points.to(dt), torch.zeros_like(joints[..., :2]))
    if focal is None:
        xy, px_per_m = scale * joints[..., :2], scale
    else:
        from ..camera.pinhole import perspective_project

        xy = perspective_project(joints, focal, center)
        px_per_m = focal / joints[..., 2:].clamp_min(1e-3)
    # the residual up to each frame's translation (the lift's own offsets are per snippet)
    offset = ((obs - xy) * w).sum(1, keepdim=True) / w.sum(1, keepdim=True).clamp_min(1e-9)
    resid = torch.where(seen[..., None], obs - xy - offset, torch.zeros_like(xy))
    slow = gaussian_smooth(resid, band) / gaussian_smooth(w, band).clamp_min(1e-6)
    fast = torch.where(seen[..., None], resid - slow, torch.zeros_like(resid))
    noise = input_noise_level(points, mask)
    k = gaussian_kernel(band)
    share_slow = float((k * k).sum())                       # white noise's share in each band
    share_fast = 1.0 - 2.0 * float(k[len(k) // 2]) + share_slow
    g_slow = g_fast = 0.0
    if bool(seen.any()) and math.isfinite(noise):
        g_slow, g_fast = _wiener_gain(slow[seen], noise, share_slow), _wiener_gain(fast[seen], noise, share_fast)
    out = joints.clone()
    out[..., :2] += (g_slow * slow + g_fast * fast) / px_per_m
    return out, DetailGains(noise, g_slow, g_fast)


def _wiener_gain(resid: torch.Tensor, noise: float, share: float) -> float:
    """``1 - noise variance / band variance`` of a band's residuals ``(n, 2)`` pixels, at least 0."""
    var = float((resid ** 2).mean()) / 2.0
    return max(0.0, 1.0 - noise ** 2 * share / max(var, 1e-12))
