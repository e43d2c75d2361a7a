"""2D input at another frame rate than the prior's: brought to the prior's rate for the lift,
and the lift brought back to the input's frames.

A snippet spans 11 frames at the prior's rate; fed 60 fps points as they are, a 30 fps prior
would see every motion at half speed. A faster input is interpolated down
(:func:`resample_points`). A slower one is not interpolated up, which smears each outlier and
each gap over two frames (held-out CMU at 24 fps, variant e: 48.3 mm P-MPJPE against 45.3 fed
as it is): each input frame goes to its nearest frame at the prior's rate, and the frames
between are missing (:func:`slot_points`). Either way the lift is interpolated back to the
input's frame times (:func:`to_input_rate`).
"""

from __future__ import annotations

from dataclasses import replace

import torch

from .result import Reconstruction


def _positions(n_out_times: torch.Tensor, n_src: int) -> tuple[torch.Tensor, torch.Tensor]:
    """For fractional source frames ``x (n,)``: the left neighbour ``i0`` and weight ``w`` of
    the right one (clamped to the source, so the ends are held)."""
    x = n_out_times.clamp(0.0, n_src - 1.0)
    i0 = x.floor().long().clamp(0, max(n_src - 2, 0))
    return i0, (x - i0).clamp(0.0, 1.0)


def resample_points(points: torch.Tensor, mask: torch.Tensor, confidence: torch.Tensor | None,
                    fps_in: float, fps_out: float):
    """2D points ``(T, J, 2)``, their mask ``(T, J)`` and optional confidence ``(T, J)`` at
    ``fps_in`` -> the same at ``fps_out`` (frames at ``0, 1/fps_out, ...`` up to the input's
    last time), by linear interpolation. An output point is observed only where the input
    frames it blends are, and takes the lower of their confidences.

    Example:
        >>> import torch
        >>> p = torch.arange(6, dtype=torch.float64).reshape(3, 1, 2)      # 3 frames at 20 fps
        >>> q, m, _ = resample_points(p, torch.ones(3, 1, dtype=torch.bool), None, 20.0, 40.0)
        >>> q[:, 0, 0].tolist(), m.all().item()
        ([0.0, 1.0, 2.0, 3.0, 4.0], True)
    """
    T = points.shape[0]
    if T == 1:
        return points.clone(), mask.clone(), None if confidence is None else confidence.clone()
    n_out = int((T - 1) * fps_out / fps_in + 1e-6) + 1
    i0, w = _positions(torch.arange(n_out, dtype=torch.float64) * (fps_in / fps_out), T)
    i1 = i0 + 1
    m0, m1 = mask[i0], mask[i1]
    w_ = w[:, None]
    need0, need1 = w_ < 1 - 1e-9, w_ > 1e-9
    seen = (~need0 | m0) & (~need1 | m1)
    p0 = torch.where(m0[..., None], points[i0], points[i1])
    p1 = torch.where(m1[..., None], points[i1], points[i0])
    out = (1 - w_[..., None]) * p0 + w_[..., None] * p1
    out = torch.where(seen[..., None], out, torch.full_like(out, float("nan")))
    conf = None
    if confidence is not None:
        big = torch.ones_like(confidence[i0])
        conf = torch.minimum(torch.where(need0, confidence[i0], big), torch.where(need1, confidence[i1], big))
        conf = torch.where(seen, conf, torch.zeros_like(conf))
    return out, seen, conf


def input_slots(num_frames: int, fps_in: float, fps_out: float) -> torch.Tensor:
    """``(T,)`` the nearest frame at ``fps_out`` of every input frame (all distinct where
    ``fps_out >= fps_in``)."""
    return (torch.arange(num_frames, dtype=torch.float64) * (fps_out / fps_in)).round().long()


def slot_points(points: torch.Tensor, mask: torch.Tensor, confidence: torch.Tensor | None,
                fps_in: float, fps_out: float):
    """2D points ``(T, J, 2)``, mask and optional confidence ``(T, J)`` at ``fps_in`` placed at
    their :func:`input_slots` of a sequence at the faster ``fps_out``; the other frames are
    missing.

    Example:
        >>> import torch
        >>> p = torch.ones(4, 1, 2, dtype=torch.float64)                   # 4 frames at 24 fps
        >>> q, m, _ = slot_points(p, torch.ones(4, 1, dtype=torch.bool), None, 24.0, 30.0)
        >>> m[:, 0].int().tolist()
        [1, 1, 1, 0, 1]
    """
    slots = input_slots(points.shape[0], fps_in, fps_out)
    n = int(slots[-1]) + 1
    out = torch.full((n, *points.shape[1:]), float("nan"), dtype=points.dtype)
    seen = torch.zeros(n, mask.shape[1], dtype=torch.bool)
    out[slots], seen[slots] = points, mask
    conf = None
    if confidence is not None:
        conf = torch.zeros(n, confidence.shape[1], dtype=confidence.dtype)
        conf[slots] = confidence
    return out, seen, conf


def resample_frames(x: torch.Tensor, fps_in: float, fps_out: float, n_out: int) -> torch.Tensor:
    """Per-frame values ``(T, ...)`` at ``fps_in`` -> ``(n_out, ...)`` at ``fps_out``, linear
    in time (the last value is held past the input's end)."""
    if x.shape[0] == 1:
        return x.expand(n_out, *x.shape[1:]).clone()
    i0, w = _positions(torch.arange(n_out, dtype=torch.float64) * (fps_in / fps_out), x.shape[0])
    w = w.reshape(-1, *([1] * (x.dim() - 1))).to(x.dtype)
    return (1 - w) * x[i0] + w * x[i0 + 1]


def to_input_rate(res: Reconstruction, num_frames: int, fps: float) -> Reconstruction:
    """A lift made at the prior's rate (``res.fps``), back at the input's ``num_frames``
    frames at ``fps``: per-frame fields interpolated in time (contacts by the nearest frame),
    window starts given in input frames, ``fps`` set to the input's."""
    prior_fps = res.fps
    at = lambda t: resample_frames(t, prior_fps, fps, num_frames)
    contacts = None
    if res.contacts is not None:
        contacts = res.contacts[input_slots(num_frames, fps, prior_fps).clamp(0, res.contacts.shape[0] - 1)]
    starts = (res.window_starts.double() * (fps / prior_fps)).round().long()
    return replace(res, joints3d=at(res.joints3d), joint_std=at(res.joint_std), inlier_prob=at(res.inlier_prob),
                   contacts=contacts, window_starts=starts, fps=float(fps))
