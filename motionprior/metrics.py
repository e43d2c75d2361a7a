"""Errors between estimated and true 3D joints, in the units of the input (metres in, metres out).

Shapes use ``T`` frames and ``J`` joints: ``pred`` and ``true`` are ``(T, J, 3)``.

Example:
    >>> import torch
    >>> true = torch.randn(10, 20, 3, generator=torch.Generator().manual_seed(0))
    >>> float(mpjpe(true, true))
    0.0
"""

from __future__ import annotations

import torch

from .errors import MotionPriorError
from .skeleton import BONES, JOINT_INDEX

_PELVIS = JOINT_INDEX["pelvis"]


def _check(pred: torch.Tensor, true: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    pred, true = torch.as_tensor(pred, dtype=torch.float64), torch.as_tensor(true, dtype=torch.float64)
    if pred.shape != true.shape or pred.dim() != 3 or pred.shape[-1] != 3:
        raise MotionPriorError(f"expected pred and true of one shape (T, J, 3); got {tuple(pred.shape)} and {tuple(true.shape)}")
    return pred, true


def per_joint_error(pred, true) -> torch.Tensor:
    """``(T, J)`` Euclidean distances, no alignment."""
    pred, true = _check(pred, true)
    return (pred - true).norm(dim=-1)


def mpjpe(pred, true) -> torch.Tensor:
    """Mean per-joint position error after aligning the pelvis of every frame."""
    pred, true = _check(pred, true)
    return per_joint_error(pred - pred[:, _PELVIS : _PELVIS + 1], true - true[:, _PELVIS : _PELVIS + 1]).mean()


def n_mpjpe(pred, true) -> torch.Tensor:
    """MPJPE after the least-squares scale per frame (pelvis-aligned), as in Rhodin et al. 2018."""
    pred, true = _check(pred, true)
    p = pred - pred[:, _PELVIS : _PELVIS + 1]
    t = true - true[:, _PELVIS : _PELVIS + 1]
    scale = (p * t).sum((1, 2), keepdim=True) / (p * p).sum((1, 2), keepdim=True).clamp_min(1e-12)
    return per_joint_error(scale * p, t).mean()


def similarity_align(pred: torch.Tensor, true: torch.Tensor) -> torch.Tensor:
    """Align ``pred`` to ``true`` by one similarity transform (rotation, scale, translation, no
    reflection) over the leading batch of points: ``(..., N, 3)`` each; Umeyama 1991."""
    mp_, mt = pred.mean(-2, keepdim=True), true.mean(-2, keepdim=True)
    p, t = pred - mp_, true - mt
    cov = p.transpose(-1, -2) @ t
    U, S, Vh = torch.linalg.svd(cov)
    d = torch.sign(torch.det(U @ Vh))
    E = torch.ones_like(S)
    E[..., -1] = d
    R = (U * E[..., None, :]) @ Vh
    scale = (S * E).sum(-1) / (p * p).sum((-1, -2)).clamp_min(1e-12)
    return scale[..., None, None] * p @ R + mt


def p_mpjpe(pred, true) -> torch.Tensor:
    """MPJPE after a per-frame Procrustes similarity alignment (no reflection)."""
    pred, true = _check(pred, true)
    return per_joint_error(similarity_align(pred, true), true).mean()


def p_mpjpe_per_frame(pred, true) -> torch.Tensor:
    """``(T,)`` per-frame P-MPJPE."""
    pred, true = _check(pred, true)
    return per_joint_error(similarity_align(pred, true), true).mean(1)


def rigid_sequence_error(pred, true) -> torch.Tensor:
    """The paper's error "after subtracting rigid motion": one similarity transform for the
    whole sequence, then the mean per-joint distance."""
    pred, true = _check(pred, true)
    T, J, _ = pred.shape
    aligned = similarity_align(pred.reshape(1, T * J, 3), true.reshape(1, T * J, 3)).reshape(T, J, 3)
    return per_joint_error(aligned, true).mean()


def acceleration_error(pred, true, fps: float) -> torch.Tensor:
    """Mean norm of the difference of second finite differences (units / s^2), pelvis-aligned."""
    pred, true = _check(pred, true)
    if pred.shape[0] < 3:
        return torch.zeros((), dtype=torch.float64)
    p = pred - pred[:, _PELVIS : _PELVIS + 1]
    t = true - true[:, _PELVIS : _PELVIS + 1]
    acc = lambda x: (x[2:] - 2 * x[1:-1] + x[:-2]) * fps * fps
    return (acc(p) - acc(t)).norm(dim=-1).mean()


def bone_length_std(joints) -> torch.Tensor:
    """Mean over bones of the standard deviation over time of each bone's length."""
    joints = torch.as_tensor(joints, dtype=torch.float64)
    c, p = torch.tensor(BONES).T
    return (joints[:, c] - joints[:, p]).norm(dim=-1).std(0).mean()


def foot_skating(joints, contacts, fps: float, up: int = 1) -> torch.Tensor:
    """Mean horizontal speed (units / s) of feet while in contact.

    Args:
        joints: ``(T, J, 3)``; the horizontal plane is the one orthogonal to axis ``up``.
        contacts: ``(T, 2)`` booleans for the (left, right) foot.
    """
    joints = torch.as_tensor(joints, dtype=torch.float64)
    contacts = torch.as_tensor(contacts, dtype=torch.bool)
    if contacts.shape != (joints.shape[0], 2):
        raise MotionPriorError(f"contacts must be (T, 2) booleans; got {tuple(contacts.shape)}")
    horizontal = [a for a in range(3) if a != up]
    speeds = []
    for side, (ankle, toe) in enumerate((("l_ankle", "l_toe"), ("r_ankle", "r_toe"))):
        foot = joints[:, [JOINT_INDEX[ankle], JOINT_INDEX[toe]]][..., horizontal].mean(1)  # (T, 2)
        v = (foot[1:] - foot[:-1]).norm(dim=-1) * fps
        both = contacts[1:, side] & contacts[:-1, side]
        speeds.append(v[both])
    speeds = torch.cat(speeds)
    return speeds.mean() if speeds.numel() else torch.zeros((), dtype=torch.float64)


def flip_share(pred, true) -> torch.Tensor:
    """Share of frames whose P-MPJPE exceeds twice the sequence median (left/right or depth flips)."""
    per_frame = p_mpjpe_per_frame(pred, true)
    return (per_frame > 2.0 * per_frame.median()).double().mean()


def uncertainty_coverage(pred, true, std, k: float = 2.0) -> torch.Tensor:
    """Share of joints whose error lies within ``k`` predicted standard deviations.

    The error is a joint's distance after the per-frame Procrustes alignment of
    :func:`p_mpjpe` (the posterior describes the pose, not the camera); its predicted spread is
    the RMS radius ``sqrt(trace Sigma) = sqrt(3) * std`` of the joint's posterior. A calibrated
    posterior puts 95 % (all variance along one axis) to 99 % (isotropic) of joints inside
    ``k = 2``.

    Args:
        pred, true: ``(T, J, 3)``; std: ``(T, J)`` per-axis posterior std
            (:attr:`~motionprior.Reconstruction.joint_std`), same units.

    Returns:
        A scalar in [0, 1].
    """
    pred, true = _check(pred, true)
    std = torch.as_tensor(std, dtype=torch.float64)
    if std.shape != pred.shape[:2]:
        raise MotionPriorError(f"expected std of shape {tuple(pred.shape[:2])}; got {tuple(std.shape)}")
    err = per_joint_error(similarity_align(pred, true), true)
    return (err <= k * 3 ** 0.5 * std).double().mean()
