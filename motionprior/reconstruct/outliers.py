"""A temporal screen for outlier points, before the EM (beyond the paper).

The EM's first E-step weighs every observed point fully: its inlier weights only exist once a
snippet has been fit. Outliers then pull the first camera and the component screening, and on
motion the prior fits loosely (another studio's rig) the later iterations never recover: a fifth
of the good points end up rejected. Detector glitches and gross outliers are isolated in time,
so a point far from the running median of its own track is suspect. The screen only sets the
first E-step's weights; the EM's own inlier probabilities decide from the second on, and can
take a screened point back.

Shapes: ``T`` frames, ``J`` points.
"""

from __future__ import annotations

import warnings

import numpy as np
import torch


def running_median(x: np.ndarray, width: int) -> np.ndarray:
    """NaN-aware running median along axis 0 of ``(T, ...)``; NaN where under half the window is finite.

    Example:
        >>> import numpy as np
        >>> from motionprior.reconstruct.outliers import running_median
        >>> running_median(np.array([1.0, 2.0, 90.0, 4.0, 5.0]), 3).tolist()
        [1.5, 2.0, 4.0, 5.0, 4.5]
    """
    T = x.shape[0]
    half = width // 2
    pad = np.concatenate([np.full((half,) + x.shape[1:], np.nan), x, np.full((half,) + x.shape[1:], np.nan)])
    win = np.stack([pad[i:i + T] for i in range(width)])                      # (width, T, ...)
    enough = np.isfinite(win).sum(0) > half
    with warnings.catch_warnings():  # windows without a finite value are masked below
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(win, axis=0)
    return np.where(enough, med, np.nan)


def temporal_outliers(points2d: torch.Tensor, mask: torch.Tensor, threshold: float = 0.1,
                      width: int = 5) -> torch.Tensor:
    """Points farther than ``threshold`` body sizes from the running median of their track.

    The body size is the median over frames of the diagonal of the median-filtered points'
    bounding box, so the outliers themselves do not set it. A point whose window holds too few
    observations to judge is kept.

    Args:
        points2d: ``(T, J, 2)`` pixels; mask: ``(T, J)`` bool, observed points.
        threshold: distance, in body sizes, beyond which a point is flagged.
        width: frames of the running median (odd).

    Returns:
        ``(T, J)`` bool, True for a flagged point (always observed).

    Example:
        >>> import torch
        >>> from motionprior.reconstruct.outliers import temporal_outliers
        >>> t = torch.linspace(0, 1, 30, dtype=torch.float64)
        >>> pts = torch.stack([torch.stack([100 * t + 10 * j, 50 + 20 * j + 0 * t], -1) for j in range(20)], 1)
        >>> pts[12, 7] += 300.0
        >>> flagged = temporal_outliers(pts, torch.ones(30, 20, dtype=torch.bool))
        >>> flagged.nonzero().tolist()
        [[12, 7]]
    """
    pts = torch.where(mask[..., None], points2d, torch.full_like(points2d, float("nan")))
    x = pts.detach().to(torch.float64).cpu().numpy()
    med = running_median(x, width)                                             # (T, J, 2)
    with warnings.catch_warnings():  # frames without a finite point give NaN and are skipped
        warnings.simplefilter("ignore", RuntimeWarning)
        diag = np.linalg.norm(np.nanmax(med, axis=1) - np.nanmin(med, axis=1), axis=-1)
    diag = diag[np.isfinite(diag)]
    if diag.size == 0:
        return torch.zeros_like(mask)
    size = float(np.median(diag))
    dist = np.linalg.norm(x - med, axis=-1)
    flagged = np.isfinite(dist) & (dist > threshold * size)
    return torch.as_tensor(flagged, device=mask.device) & mask
