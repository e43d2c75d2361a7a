"""Body proportions of the 2D source against the prior's (beyond the paper).

A detector, a tracker or another studio's rig places joints differently from the mocap the prior
learned (MediaPipe's hips sit higher than CMU's, its shins come out a third shorter). Fed as it
is, the lift bends knees and elbows towards the camera to shorten the bones it cannot shrink.
Under an orthographic camera a person whose bones are ``c_b`` times the prior's projects to the
prior's person with each 2D bone vector times ``c_b``, so rescaling the 2D bones by ``1 / c_b``
along the kinematic tree, lifting, and rescaling the 3D bones by ``c_b`` is exact.

``c_b`` comes from the longest each bone appears over the sequence (its upper quantile, after a
short running median that drops isolated outliers): a long bone passes near the image plane at
some point in ordinary motion, and a projection can only shorten it.

Shapes: ``T`` frames, ``J = 20`` joints; bone ``b`` is joint ``b``'s link to its parent.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ..skeleton import JOINT_NAMES, LR_SWAP, PARENTS
from .outliers import running_median
from .posterior import PriorTensors

#: Bones whose 2D length sets the sequence's pixels per metre: long, and upright in most poses.
SCALE_BONES: tuple[int, ...] = tuple(JOINT_NAMES.index(n) for n in (
    "chest", "neck", "l_elbow", "r_elbow", "l_knee", "r_knee", "l_ankle", "r_ankle"))
#: Bones given a factor: those upright at some point of ordinary motion, so that their longest
#: projection is their length. Hips, shoulders and feet run across the line of sight or along
#: it for whole sequences, depending on the view, and keep the prior's length; so does the
#: head, too short for its longest projection to stand out of the noise.
ADAPTED_BONES: tuple[int, ...] = SCALE_BONES + tuple(JOINT_NAMES.index(n) for n in ("l_wrist", "r_wrist"))
#: A bone whose median 2D length is under this many noise stds keeps the prior's length: its
#: longest projections would be mostly noise.
MIN_LENGTH_IN_NOISE = 10.0
#: Fewer frames than this say too little about a bone's full length: the factors stay 1.
MIN_FRAMES = 30
#: Parent of every joint, the pelvis its own (its "bone" has length 0).
_PARENT_OR_SELF: tuple[int, ...] = tuple(j if p < 0 else p for j, p in enumerate(PARENTS))


def prior_bone_lengths(pt: PriorTensors, num_joints: int = len(JOINT_NAMES)) -> torch.Tensor:
    """RMS length of every bone under each component, ``sqrt(E |x_child - x_parent|^2)``.

    Taken over the component's Gaussian, mean and covariance both: the lengths of the mean
    snippets alone come out short, most for the bones that swing. Components differ when the
    prior was fit on several rigs (CMU's two BVH rigs place hips and knees differently).

    Returns:
        ``(K, J)`` metres (0 for the pelvis, which has no parent).
    """
    K, P, _ = pt.means.shape
    L = P // num_joints
    par = torch.tensor(_PARENT_OR_SELF)
    mu = pt.means.reshape(K, L, num_joints, 3)
    mean_sq = ((mu - mu[:, :, par]) ** 2).sum(-1)                                   # (K, L, J)
    M = pt.basis.reshape(K, L, num_joints, 3, -1)
    dM = ((M - M[:, :, par]) ** 2).sum(-2)                                          # (K, L, J, r)
    lam = (pt.variances - pt.noise_var[:, None]).clamp_min(0)                        # (K, r)
    G = pt.cov.reshape(L, num_joints, 3, L, num_joints, 3)
    t, j = torch.arange(L)[:, None], torch.arange(num_joints)[None]
    g = lambda a, b: torch.diagonal(G[t, a, :, t, b, :], dim1=-2, dim2=-1).sum(-1)  # (L, J) traces
    g_d = g(j, j) + g(par[None], par[None]) - 2 * g(j, par[None])
    var = (dM * lam[:, None, None]).sum(-1) + pt.noise_var[:, None, None] * g_d[None]
    return (mean_sq + var).mean(1).sqrt()


def bone_factors(points2d: torch.Tensor, mask: torch.Tensor, ref_lengths: torch.Tensor, *,
                 quantile: float = 0.95, max_factor: float = 1.6, tolerance: float = 0.03,
                 noise: float = 0.0, min_frames: int = MIN_FRAMES, median_width: int = 5) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-bone ratio ``c_b`` of the 2D source's bone lengths to the nearest of the prior's.

    The 2D source's proportions are compared with every component's (after the best scale, on
    log lengths) and the nearest is the reference: a source on one of the prior's rigs is left
    alone. A ratio within ``tolerance`` (relative) of 1 counts as 1, and beyond it only the
    excess is kept, so the tracker's noise does not reshape a body the prior already fits. Only
    :data:`ADAPTED_BONES` get a factor; left and right share it. A bone seen in fewer than
    ``min_frames`` frames (after the running median) keeps ``c_b = 1``.

    Args:
        points2d: ``(T, J, 2)`` pixels; mask: ``(T, J)`` bool, observed points.
        ref_lengths: ``(K, J)`` or ``(J,)`` the prior's bone lengths, metres
            (:func:`prior_bone_lengths`).
        quantile: the quantile of a bone's 2D length taken as its full length.
        max_factor: ``c_b`` is clipped to ``[1 / max_factor, max_factor]``.
        noise: std of the 2D points, pixels; bones under :data:`MIN_LENGTH_IN_NOISE` of it
            keep the prior's length.

    Returns:
        ``(factors (J,), reference (J,))``: the factors (1 for the pelvis) and the bone lengths
        (metres) of the reference they are relative to.

    Example:
        >>> import torch
        >>> from motionprior.reconstruct.proportions import bone_factors
        >>> ref = torch.rand(20, dtype=torch.float64) * 0.3 + 0.1
        >>> x = torch.randn(40, 20, 2, dtype=torch.float64)
        >>> c, _ = bone_factors(x, torch.ones(40, 20, dtype=torch.bool), ref)
        >>> c.shape
        torch.Size([20])
    """
    refs = ref_lengths.detach().to(torch.float64).cpu().reshape(-1, ref_lengths.shape[-1]).numpy()  # (K, J)
    J = refs.shape[1]
    pts = points2d.detach().to(torch.float64).cpu().numpy()
    ok = mask.detach().cpu().numpy().astype(bool)
    par = np.array(_PARENT_OR_SELF)
    length = np.linalg.norm(pts - pts[:, par], axis=-1)                       # (T, J)
    length = np.where(ok & ok[:, par], length, np.nan)
    length = running_median(length, median_width) if median_width > 1 else length
    def full_lengths(v_all):
        full, typical = np.full(J, np.nan), np.full(J, np.nan)
        for b in range(J):
            v = np.concatenate([v_all[:, b], v_all[:, LR_SWAP[b]]])
            v = v[np.isfinite(v)]
            if len(v) >= 2 * min_frames:
                full[b], typical[b] = np.quantile(v, quantile), np.median(v)
        return full, typical

    full, _ = full_lengths(length)
    # outliers that the running median let through (say, where a run of missing frames left
    # only them) are longer than any rig's bone at the sequence's scale: drop them
    ratio = full[list(SCALE_BONES)] / refs.mean(0)[list(SCALE_BONES)]
    s0 = np.median(ratio[np.isfinite(ratio)]) if np.isfinite(ratio).any() else np.nan
    if np.isfinite(s0):
        length = np.where(length > 1.5 * s0 * refs.max(0), np.nan, length)
    full, typical = full_lengths(length)
    ones = torch.ones(J, dtype=torch.float64)
    use = [b for b in ADAPTED_BONES if np.isfinite(full[b]) and typical[b] >= MIN_LENGTH_IN_NOISE * noise
           and full[b] > 0 and (refs[:, b] > 0).all()]
    scaled = [b for b in use if b in SCALE_BONES]
    if len(scaled) < 2:
        return ones, torch.as_tensor(refs.mean(0))
    logr = np.log(full[use])[None] - np.log(refs[:, use])                      # (K, U)
    pos = [use.index(b) for b in scaled]
    logr = logr - np.median(logr[:, pos], axis=1, keepdims=True)              # scale-free
    k = int(np.argmin((logr ** 2).sum(1)))
    excess = np.sign(logr[k]) * np.clip(np.abs(logr[k]) - math.log1p(tolerance), 0.0, None)
    out = np.ones(J)
    out[use] = np.clip(np.exp(excess), 1.0 / max_factor, max_factor)
    out[0] = 1.0
    return torch.as_tensor(out), torch.as_tensor(refs[k])


def rescale_bones(x: torch.Tensor, factors: torch.Tensor, ref_lengths: torch.Tensor | None = None,
                  anchors: torch.Tensor | None = None) -> torch.Tensor:
    """Scale every bone vector by its factor, down the kinematic tree from the pelvis.

    A point whose parent is missing (NaN) or not an anchor hangs from its nearest observed
    anchor ancestor, scaled by the mean factor of the bones between them (weighted by
    ``ref_lengths``); with no such ancestor it stays where it is. A missing point stays missing.

    Args:
        x: ``(..., J, D)`` points (2D pixels or 3D metres).
        factors: ``(J,)``; ref_lengths: ``(J,)`` metres (equal weights when ``None``).
        anchors: ``(..., J)`` bool, the observed points children may hang from (all when
            ``None``): a suspect point is rescaled itself but drags no child.

    Returns:
        ``(..., J, D)``: each observed child at ``anchor' + c (child - anchor)``.

    Example:
        >>> import torch
        >>> from motionprior.reconstruct.proportions import rescale_bones
        >>> x = torch.randn(5, 20, 3, dtype=torch.float64)
        >>> torch.allclose(rescale_bones(rescale_bones(x, torch.full((20,), 2.0)), torch.full((20,), 0.5)), x)
        True
    """
    f = factors.to(x.dtype)
    w = torch.ones_like(f) if ref_lengths is None else ref_lengths.to(x.dtype)
    seen = torch.isfinite(x).all(-1)                                           # (..., J)
    sound = seen if anchors is None else seen & anchors
    out: list[torch.Tensor] = []
    anchor_in: list[torch.Tensor] = []     # the nearest observed ancestor-or-self, input and output
    anchor_out: list[torch.Tensor] = []
    path_fw: list[torch.Tensor] = []       # sum of f * w and of w from that anchor down to here
    path_w: list[torch.Tensor] = []
    zero = torch.zeros(x.shape[:-2] + (1,), dtype=x.dtype, device=x.device)
    nan = torch.full_like(x[..., 0, :], float("nan"))
    for j in range(x.shape[-2]):  # parents come before their children
        xj, sj, aj = x[..., j, :], seen[..., j, None], sound[..., j, None]
        p = PARENTS[j]
        if p < 0:
            oj = xj
            fw, ww = zero, zero
        else:
            fw, ww = path_fw[p] + f[j] * w[j], path_w[p] + w[j]
            has = torch.isfinite(anchor_in[p]).all(-1, keepdim=True)
            oj = torch.where(has, anchor_out[p] + (fw / ww) * (xj - anchor_in[p]), xj)
        oj = torch.where(sj, oj, xj)
        out.append(oj)
        anchor_in.append(torch.where(aj, xj, nan if p < 0 else anchor_in[p]))
        anchor_out.append(torch.where(aj, oj, nan if p < 0 else anchor_out[p]))
        path_fw.append(torch.where(aj, zero, fw))
        path_w.append(torch.where(aj, zero, ww))
    return torch.stack(out, dim=-2)
