"""The flat baseline and the 2D helpers shared by all baselines.

Every baseline takes ``points2d`` of shape ``(T, J, 2)`` in pixels (u right, v down, ``NaN`` for a
missing point; ``J = 20`` in :data:`~motionprior.skeleton.JOINT_NAMES` order) and returns
``joints3d`` ``(T, J, 3)`` in metres in the camera frame of :mod:`motionprior.camera` (x right,
y down, z away from the camera), up to a translation.

**Scale.** The image scale ``s`` (pixels per metre) is not given to the baselines. It is estimated
from the 2D points by :func:`estimate_scale`: for each of a few segments that stay roughly
vertical in everyday motion (spine, neck, thighs, shins, upper arms, forearms; see
:data:`SCALE_BONES`) the 90 % quantile over frames of its 2D length is taken (a high quantile,
because foreshortening only ever shortens a segment; missing points are skipped), and
``s = sum(quantile 2D lengths) / sum(reference 3D lengths)`` over the measurable segments. The
reference lengths are those of a typical adult (:data:`DEFAULT_BONE_LENGTHS`, about 1.70 m
tall) or, for the learnt baselines, the mean lengths of the training motions
(:func:`reference_lengths`). Output metres are therefore metres *of a reference-size body*: a
person 10 % taller than the reference comes out 10 % too small, which the scale-aligned metrics
(P-MPJPE, N-MPJPE) ignore.

Example:
    >>> import math, torch
    >>> from motionprior.camera import project
    >>> from motionprior.synth import generate_dataset
    >>> m = generate_dataset(1, 1, num_frames=20, seed=0)[0]
    >>> uv = project(torch.as_tensor(m.joints), torch.tensor(math.pi / 3), torch.tensor(200.0),
    ...              torch.tensor([320.0, 240.0]))
    >>> out = flat_lift(uv)
    >>> out.shape, float(out[..., 2].abs().max())
    (torch.Size([20, 20, 3]), 0.0)
"""

from __future__ import annotations

import numpy as np
import torch

from ..errors import MotionPriorError
from ..motion import Motion
from ..skeleton import JOINT_INDEX, NUM_JOINTS

__all__ = ["DEFAULT_BONE_LENGTHS", "SCALE_BONES", "check_points2d", "estimate_scale",
           "estimate_scale_batch", "fill_missing", "flat_lift", "interpolate_time",
           "reference_lengths"]

_PELVIS = JOINT_INDEX["pelvis"]

#: ``(a, b)`` joint-index pairs of the segments whose 2D length measures the image scale: the ones
#: that are close to vertical in most poses, so that camera yaw barely foreshortens them.
SCALE_BONES: tuple[tuple[int, int], ...] = tuple(
    (JOINT_INDEX[a], JOINT_INDEX[b]) for a, b in (
        ("pelvis", "chest"), ("chest", "neck"), ("neck", "head"),
        ("l_hip", "l_knee"), ("l_knee", "l_ankle"), ("r_hip", "r_knee"), ("r_knee", "r_ankle"),
        ("l_shoulder", "l_elbow"), ("l_elbow", "l_wrist"),
        ("r_shoulder", "r_elbow"), ("r_elbow", "r_wrist"),
    )
)

#: Typical 3D lengths (metres) of :data:`SCALE_BONES`, of an adult about 1.70 m tall (the mean
#: proportions of :mod:`motionprior.synth` bodies, which follow standard anthropometric tables).
DEFAULT_BONE_LENGTHS: tuple[float, ...] = (0.27, 0.26, 0.15, 0.435, 0.44, 0.435, 0.44,
                                           0.33, 0.26, 0.33, 0.26)

#: Quantile over frames of each segment's 2D length used by :func:`estimate_scale`.
SCALE_QUANTILE = 0.9


def check_points2d(points2d, name: str = "points2d") -> torch.Tensor:
    """Validate 2D input and return it as a float64 tensor ``(T, J, 2)`` (NaN = missing).

    Raises:
        MotionPriorError: wrong shape, infinite values, or every point missing.
    """
    try:
        p = torch.as_tensor(np.asarray(points2d) if not torch.is_tensor(points2d) else points2d)
    except (TypeError, ValueError) as exc:
        raise MotionPriorError(f"{name} must be an array of shape (T, {NUM_JOINTS}, 2): {exc}") from exc
    if p.dim() != 3 or p.shape[1:] != (NUM_JOINTS, 2) or p.shape[0] < 1:
        raise MotionPriorError(f"{name} must have shape (T, {NUM_JOINTS}, 2) with T >= 1; got {tuple(p.shape)}")
    if not (p.is_floating_point() or p.dtype in (torch.int32, torch.int64)):
        raise MotionPriorError(f"{name} must hold numbers; got dtype {p.dtype}")
    p = p.detach().to(torch.float64).cpu()
    if torch.isinf(p).any():
        raise MotionPriorError(f"{name} holds inf; mark missing points with NaN")
    # a point is missing when either coordinate is NaN
    missing = torch.isnan(p).any(-1, keepdim=True)
    p = p.masked_fill(missing, float("nan"))
    if missing.all():
        raise MotionPriorError(f"every point of {name} is missing (NaN); nothing to lift")
    return p


def reference_lengths(motions: list[Motion] | torch.Tensor | np.ndarray) -> torch.Tensor:
    """Mean 3D lengths (metres) of :data:`SCALE_BONES` over motions: ``(len(SCALE_BONES),)``.

    Args:
        motions: a list of :class:`Motion`, or joints ``(..., J, 3)`` in metres.
    """
    if isinstance(motions, (list, tuple)):
        if not motions:
            raise MotionPriorError("reference_lengths needs at least one motion")
        joints = torch.cat([torch.as_tensor(m.joints, dtype=torch.float64) for m in motions])
    else:
        joints = torch.as_tensor(np.asarray(motions), dtype=torch.float64)
    a, b = torch.tensor(SCALE_BONES).T
    return (joints[..., a, :] - joints[..., b, :]).norm(dim=-1).reshape(-1, len(SCALE_BONES)).mean(0)


def _ref(ref_lengths) -> torch.Tensor:
    ref = torch.as_tensor(DEFAULT_BONE_LENGTHS if ref_lengths is None else ref_lengths, dtype=torch.float64)
    if ref.shape != (len(SCALE_BONES),) or not (ref > 0).all():
        raise MotionPriorError(f"ref_lengths must be {len(SCALE_BONES)} positive lengths; got {tuple(ref.shape)}")
    return ref


def estimate_scale_batch(points2d: torch.Tensor, ref_lengths=None,
                         quantile: float = SCALE_QUANTILE) -> torch.Tensor:
    """:func:`estimate_scale` of a batch of clips ``(B, T, J, 2)`` pixels -> ``(B,)`` pixels/metre.

    A clip with no measurable segment (no frame with both ends of one) falls back on its
    2D height: the ``quantile`` of the per-frame vertical extent over a 1.70 m body.
    """
    ref = _ref(ref_lengths).to(points2d.device)
    a, b = torch.tensor(SCALE_BONES).T
    lengths = (points2d[..., a, :] - points2d[..., b, :]).norm(dim=-1)  # (B, T, nb), NaN if missing
    q = torch.nanquantile(lengths.transpose(1, 2).to(torch.float64), quantile, dim=-1)  # (B, nb)
    ok = ~torch.isnan(q)
    num = torch.where(ok, q, torch.zeros_like(q)).sum(-1)
    den = torch.where(ok, ref.expand_as(q), torch.zeros_like(q)).sum(-1)
    scale = num / den.clamp_min(1e-12)
    v = points2d[..., 1].to(torch.float64)
    extent = (torch.nan_to_num(v, nan=-np.inf).amax(-1) - torch.nan_to_num(v, nan=np.inf).amin(-1))
    extent = torch.where(torch.isfinite(extent), extent, torch.full_like(extent, float("nan")))
    fallback = torch.nanquantile(extent, quantile, dim=-1) / 1.70
    scale = torch.where((den > 0) & (scale > 0), scale, fallback)
    return scale


def estimate_scale(points2d, ref_lengths=None, quantile: float = SCALE_QUANTILE) -> float:
    """Image scale in pixels per metre, estimated from 2D points ``(T, J, 2)`` (NaN = missing).

    See the module docstring: ``sum_b quantile_t(|2D segment b|) / sum_b ref_lengths[b]`` over the
    segments of :data:`SCALE_BONES` that are visible in at least one frame.

    Raises:
        MotionPriorError: when no scale can be measured (e.g. a single visible point).
    """
    p = check_points2d(points2d)
    s = float(estimate_scale_batch(p[None], ref_lengths, quantile)[0])
    if not np.isfinite(s) or s <= 0:
        raise MotionPriorError("cannot estimate the image scale: too few visible points in points2d")
    return s


def interpolate_time(x: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """Fill invalid frames of ``x`` ``(T, ...)`` by linear interpolation in time between valid
    frames (``valid`` ``(T,)`` bool), holding the first/last valid value at the ends."""
    T = x.shape[0]
    if valid.all() or not valid.any():
        return x.clone()
    shape = (T,) + (1,) * (x.dim() - 1)
    tv = torch.nonzero(valid).flatten()
    if len(tv) == 1:
        return x[tv[0]].expand_as(x).clone()
    t = torch.arange(T)
    idx = torch.searchsorted(tv, t).clamp(1, len(tv) - 1)
    t0, t1 = tv[idx - 1], tv[idx]
    w = ((t - t0).double() / (t1 - t0).double()).clamp(0.0, 1.0).to(x.dtype).reshape(shape)
    out = (1 - w) * x[t0] + w * x[t1]
    return torch.where(valid.reshape(shape), x, out)


def fill_missing(points2d: torch.Tensor) -> torch.Tensor:
    """Impute missing points ``(T, J, 2)``: linear interpolation in time per joint (the nearest
    observation at the ends); a joint never seen is put at the mean of its frame's points."""
    p = points2d.clone()
    seen = ~torch.isnan(p[..., 0])  # (T, J)
    for j in range(p.shape[1]):
        if seen[:, j].any():
            p[:, j] = interpolate_time(p[:, j], seen[:, j])
    never = ~seen.any(0)
    if never.any():
        centre = p[:, ~never].mean(1, keepdim=True)  # (T, 1, 2)
        p[:, never] = centre.expand(-1, int(never.sum()), -1)
    return p


def flat_lift(points2d, scale: float | None = None, ref_lengths=None) -> torch.Tensor:
    """Flat baseline: every point at depth 0, metres from pixels by the (estimated) image scale.

    Args:
        points2d: ``(T, J, 2)`` pixels, u right, v down; NaN marks a missing point (filled by
            :func:`fill_missing`, linear interpolation in time).
        scale: pixels per metre; ``None`` estimates it with :func:`estimate_scale`.
        ref_lengths: reference 3D segment lengths for the scale estimate (default: a 1.70 m adult).

    Returns:
        ``(T, J, 3)`` float32 metres, camera frame (x right, y down, z = 0): ``(u, v) / scale``
        minus the mean 2D pelvis position.

    Example:
        >>> import torch
        >>> p = torch.zeros(3, 20, 2); p[:, 3, 1] = -100.0       # the head 100 px above the rest
        >>> float(flat_lift(p, scale=200.0)[0, 3, 1])             # 0.5 m up: y is down
        -0.5
    """
    p = check_points2d(points2d)
    s = estimate_scale(p, ref_lengths) if scale is None else float(scale)
    if not (np.isfinite(s) and s > 0):
        raise MotionPriorError(f"scale must be a positive number of pixels per metre; got {scale!r}")
    p = fill_missing(p)
    centre = p[:, _PELVIS].mean(0)
    xy = (p - centre) / s
    return torch.cat([xy, torch.zeros_like(xy[..., :1])], -1).to(torch.float32)
