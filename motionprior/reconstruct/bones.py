"""One skeleton for the whole sequence: constant bone lengths (beyond the paper).

Each snippet is lifted on its own, so a bone's length drifts from window to window, the most
where the 2D is poor. A person's bones do not change: every bone is held at its median length
over the sequence by a few sweeps of constraint projection. Each sweep moves a bone's two ends
along the bone, in proportion to their posterior variances, so the well-determined joint stays
and the uncertain one gives way.

Shapes: ``T`` frames, ``J = 20`` joints; bone ``(c, p)`` of :data:`~motionprior.BONES`.
"""

from __future__ import annotations

import numpy as np
import torch

from ..skeleton import BONES


def sequence_bone_lengths(joints: torch.Tensor) -> torch.Tensor:
    """Median length of every bone over the frames: ``(T, J, 3) -> (len(BONES),)``, input units.

    Example:
        >>> import torch
        >>> from motionprior.reconstruct.bones import sequence_bone_lengths
        >>> sequence_bone_lengths(torch.zeros(4, 20, 3)).shape
        torch.Size([19])
    """
    c, p = torch.tensor(BONES).T
    return (joints[:, c] - joints[:, p]).norm(dim=-1).median(0).values


def fix_bone_lengths(joints: torch.Tensor, variance: torch.Tensor | None = None,
                     lengths: torch.Tensor | None = None, sweeps: int = 8) -> torch.Tensor:
    """Project every frame onto the skeleton with bone lengths ``lengths``.

    Args:
        joints: ``(T, J, 3)``.
        variance: ``(T, J)`` posterior variance of each joint (equal shares when ``None``).
        lengths: ``(len(BONES),)`` target lengths; the sequence medians when ``None``.
        sweeps: Gauss-Seidel sweeps over the bones, root to leaves.

    Returns:
        ``(T, J, 3)``; a bone of zero length is left alone.

    Example:
        >>> import torch
        >>> from motionprior import BONES
        >>> from motionprior.reconstruct.bones import fix_bone_lengths
        >>> x = torch.randn(30, 20, 3, dtype=torch.float64)
        >>> y = fix_bone_lengths(x, sweeps=50)
        >>> c, p = torch.tensor(BONES).T
        >>> bool(((y[:, c] - y[:, p]).norm(dim=-1).std(0) < 1e-3).all())
        True
    """
    # numpy: the sweeps are ~1,200 small operations on (T, 3) slices, where torch's per-call
    # cost would be most of the time
    x = joints.detach().cpu().numpy().astype(np.float64, copy=True)
    L = (sequence_bone_lengths(joints) if lengths is None else lengths).detach().cpu().numpy().astype(np.float64)
    v = (np.ones(x.shape[:2]) if variance is None
         else np.maximum(variance.detach().cpu().numpy().astype(np.float64), 1e-12))
    c_idx, p_idx = np.array(BONES).T
    share = (v[:, c_idx] / (v[:, c_idx] + v[:, p_idx]))[..., None]   # (T, bones, 1): the child's part
    for _ in range(sweeps):
        for b, (c, p) in enumerate(BONES):
            d = x[:, c] - x[:, p]                                    # (T, 3)
            n = np.sqrt((d * d).sum(-1, keepdims=True))
            corr = np.where(n > 0, (1.0 - L[b] / np.maximum(n, 1e-12)) * d, 0.0)
            x[:, c] -= share[:, b] * corr
            x[:, p] += (1.0 - share[:, b]) * corr
    return torch.from_numpy(x).to(dtype=joints.dtype, device=joints.device)
