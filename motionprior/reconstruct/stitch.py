"""Stitching snippets into a sequence: a joint choice of camera hypotheses over the sequence
(dynamic programming), depth-offset alignment between neighbours, and weighted blending."""

from __future__ import annotations

import torch

from ..camera import world_to_camera


def window_weights(length: int, dtype=torch.float64) -> torch.Tensor:
    """Triangular blending weights ``(L,)``: the middle of a snippet counts most."""
    t = torch.arange(length, dtype=dtype)
    return torch.minimum(t + 1, length - t)


def camera_points(snippet: torch.Tensor, theta, scale, offset, pitch=0.0, roll=0.0, at_scale=None) -> torch.Tensor:
    """Snippets in the camera frame, metres, without the unobservable depth offset.

    Args:
        snippet: ``(..., L, J, 3)`` world canonical frame; theta, scale ``(...)``; offset ``(..., 2)``.
        at_scale: optional one scale (pixels per metre) for all: each snippet is resized by
            ``scale / at_scale``, so it keeps its image, and snippets fitted with different
            camera scales (a bigger body further away) compare in one metric size.

    Returns:
        ``(..., L, J, 3)``: x, y from the image (``(u - v_u) / s``), z relative to the snippet.

    Example:
        >>> import torch
        >>> x = torch.randn(2, 11, 20, 3, dtype=torch.float64)
        >>> th, v = torch.zeros(2, dtype=torch.float64), torch.zeros(2, 2, dtype=torch.float64)
        >>> a = camera_points(x, th, torch.tensor([100.0, 100.0], dtype=torch.float64), v)
        >>> b = camera_points(x * 1.25, th, torch.tensor([80.0, 80.0], dtype=torch.float64), v, at_scale=100.0)
        >>> bool(torch.allclose(a, b))
        True
    """
    if at_scale is not None:
        snippet = snippet * (scale / at_scale)[..., None, None, None]
        scale = torch.full_like(scale, float(at_scale))
    R = world_to_camera(theta, pitch, roll)
    cam = torch.einsum("...ik,...ljk->...lji", R, snippet)
    shift = torch.zeros(*offset.shape[:-1], 3, dtype=cam.dtype, device=cam.device)
    shift[..., :2] = offset / scale[..., None]
    return cam + shift[..., None, None, :]


def _overlap(starts: torch.Tensor, n: int, length: int) -> tuple[slice, slice] | None:
    """Index ranges of the frames window ``n`` shares with window ``n + 1``."""
    a, b = int(starts[n]), int(starts[n + 1])
    if b >= a + length:
        return None
    return slice(b - a, length), slice(0, a + length - b)


def transition_costs(cam: torch.Tensor, starts: torch.Tensor, weight: float) -> list[torch.Tensor | None]:
    """``(H, H)`` disagreement costs between consecutive windows' hypotheses (nats).

    Args:
        cam: ``(N, H, L, J, 3)`` camera-frame snippets.
        starts: ``(N,)`` first frame of every window.
        weight: cost per m^2 of squared disagreement, after the best depth shift.
    """
    N, H, L = cam.shape[:3]
    costs: list[torch.Tensor | None] = []
    for n in range(N - 1):
        ov = _overlap(starts, n, L)
        if ov is None:
            costs.append(None)
            continue
        a = cam[n][:, ov[0]]                                   # (H, O, J, 3)
        b = cam[n + 1][:, ov[1]]
        d = a[:, None] - b[None]                               # (H, H, O, J, 3)
        dz = d[..., 2].mean((-1, -2), keepdim=True)
        d = torch.cat([d[..., :2], (d[..., 2] - dz)[..., None]], -1)
        costs.append(weight * (d * d).sum((-1, -2, -3)))
    return costs


def choose_hypotheses(objective: torch.Tensor, costs: list[torch.Tensor | None]) -> torch.Tensor:
    """Viterbi: hypotheses ``(N,)`` maximising the summed objective minus transition costs."""
    N, H = objective.shape
    score = objective[0].clone()
    back = []
    for n in range(1, N):
        c = costs[n - 1]
        trans = score[:, None] - (c if c is not None else torch.zeros(H, H, dtype=score.dtype))
        best, arg = trans.max(0)
        back.append(arg)
        score = best + objective[n]
    path = [int(score.argmax())]
    for arg in reversed(back):
        path.append(int(arg[path[-1]]))
    return torch.tensor(path[::-1])


def align_depths(cam: torch.Tensor, starts: torch.Tensor, enabled: bool = True) -> torch.Tensor:
    """Depth offsets ``(N,)`` that chain each window to the previous one over their overlap.

    Args:
        cam: ``(N, L, J, 3)`` chosen camera-frame snippets (depth relative to each snippet).
    """
    N, L = cam.shape[:2]
    z = torch.zeros(N, dtype=cam.dtype)
    if not enabled:
        return z
    for n in range(N - 1):
        ov = _overlap(starts, n, L)
        if ov is None:  # no shared frames: keep the mean body depth level
            z[n + 1] = z[n] + cam[n, :, :, 2].mean() - cam[n + 1, :, :, 2].mean()
        else:
            z[n + 1] = z[n] + (cam[n, ov[0], :, 2] - cam[n + 1, ov[1], :, 2]).mean()
    return z


def blend(values: torch.Tensor, starts: torch.Tensor, num_frames: int, var: torch.Tensor | None = None):
    """Weighted interpolation of overlapping windows into frames.

    Args:
        values: ``(N, L, ...)`` per-window values.
        starts: ``(N,)``.
        var: optional ``(N, L, J)`` per-window variances of ``values`` ``(N, L, J, 3)``.

    Returns:
        ``(blended (T, ...), variance (T, J) or None)``; the variance adds the spread between
        windows to their own.
    """
    N, L = values.shape[:2]
    w = window_weights(L, values.dtype)
    frames = (starts.to(torch.long)[:, None] + torch.arange(L)).flatten()     # (N L,)
    wb = w.view(1, L, *[1] * (values.dim() - 2))
    total = values.new_zeros(num_frames, *values.shape[2:]).index_add_(0, frames, (wb * values).flatten(0, 1))
    wsum = values.new_zeros(num_frames).index_add_(0, frames, w.repeat(N))
    mean = total / wsum.view(-1, *[1] * (values.dim() - 2))
    if var is None:
        return mean, None
    spread = ((values - mean[frames].view_as(values)) ** 2).sum(-1) / 3.0          # (N, L, J)
    acc = values.new_zeros(num_frames, var.shape[-1]).index_add_(0, frames, (w[:, None] * (var + spread)).flatten(0, 1))
    return mean, acc / wsum[:, None]
