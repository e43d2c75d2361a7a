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


# --------------------------------------------------------------------------------------------
# world-frame metrics, as WHAM, GVHMR and SLAHMR define them on EMDB (100-frame chunks). Every
# one is invariant to a rotation of the prediction's frame, so a camera-frame prediction and
# its world-frame version score the same.


def _chunks(T: int, size: int) -> list[slice]:
    """Consecutive chunks of ``size`` frames; a last partial chunk of at least half a chunk
    counts, a shorter one joins the chunk before it (a sequence shorter than ``size`` is one)."""
    if T <= size:
        return [slice(0, T)]
    cuts = list(range(0, T - size + 1, size))
    out = [slice(a, a + size) for a in cuts]
    rest = T - (cuts[-1] + size)
    if rest >= size // 2:
        out.append(slice(T - rest, T))
    elif rest > 0:
        out[-1] = slice(out[-1].start, T)
    return out


def _align(pred: torch.Tensor, true: torch.Tensor, fit: slice | None = None, scale: bool = True) -> torch.Tensor:
    """``pred (T, J, 3)`` moved by the transform (similarity, or rigid with ``scale=False``)
    that best fits its frames ``fit`` (all by default) to ``true``'s."""
    fit = fit or slice(None)
    p, t = pred[fit].reshape(-1, 3), true[fit].reshape(-1, 3)
    mp_, mt = p.mean(0), t.mean(0)
    pc, tc = p - mp_, t - mt
    U, S, Vh = torch.linalg.svd(pc.T @ tc)
    E = torch.ones_like(S)
    E[-1] = torch.sign(torch.det(U @ Vh))
    R = (U * E[None]) @ Vh
    s = (S * E).sum() / (pc * pc).sum().clamp_min(1e-12) if scale else torch.ones((), dtype=pred.dtype)
    return s * (pred - mp_) @ R + mt


def wa_mpjpe(pred, true, chunk: int = 100) -> torch.Tensor:
    """World-aligned MPJPE: per chunk of ``chunk`` frames, one similarity transform for all its
    joints and frames (so the trajectory counts), then the mean joint error; the mean over chunks."""
    pred, true = _check(pred, true)
    return torch.stack([per_joint_error(_align(pred[c], true[c]), true[c]).mean()
                        for c in _chunks(pred.shape[0], chunk)]).mean()


def w_mpjpe(pred, true, chunk: int = 100) -> torch.Tensor:
    """World MPJPE: per chunk, the similarity transform that fits its first two frames, applied to
    all of it (errors of the trajectory's direction and drift count in full)."""
    pred, true = _check(pred, true)
    return torch.stack([per_joint_error(_align(pred[c], true[c], fit=slice(0, 2)), true[c]).mean()
                        for c in _chunks(pred.shape[0], chunk)]).mean()


def root_translation_error(pred, true, chunk: int = 100) -> torch.Tensor:
    """RTE: per chunk, the pelvis trajectory rigidly aligned (rotation and translation, no scale)
    to the truth's, its mean error over the truth's path length (a share: 0.05 is 5 %)."""
    pred, true = _check(pred, true)
    out = []
    for c in _chunks(pred.shape[0], chunk):
        p, t = pred[c, _PELVIS:_PELVIS + 1], true[c, _PELVIS:_PELVIS + 1]
        path = (t[1:, 0] - t[:-1, 0]).norm(dim=-1).sum().clamp_min(1e-6)
        out.append(per_joint_error(_align(p, t, scale=False), t).mean() / path)
    return torch.stack(out).mean()


def jitter(joints, fps: float) -> torch.Tensor:
    """Mean norm of the joints' third finite difference (jerk), units / s^3."""
    joints = torch.as_tensor(joints, dtype=torch.float64)
    if joints.shape[0] < 4:
        return torch.zeros((), dtype=torch.float64)
    jerk = joints[3:] - 3 * joints[2:-1] + 3 * joints[1:-2] - joints[:-3]
    return jerk.norm(dim=-1).mean() * fps ** 3


def foot_sliding(pred, true, threshold: float = 0.01) -> torch.Tensor:
    """Mean displacement per frame (units) of the predicted ankles and toes in the frames where the
    true one moves less than ``threshold`` (units per frame): planted in the truth."""
    pred, true = _check(pred, true)
    feet = [JOINT_INDEX[n] for n in ("l_ankle", "l_toe", "r_ankle", "r_toe")]
    step_t = (true[1:, feet] - true[:-1, feet]).norm(dim=-1)
    step_p = (pred[1:, feet] - pred[:-1, feet]).norm(dim=-1)
    planted = step_t < threshold
    return step_p[planted].mean() if bool(planted.any()) else torch.zeros((), dtype=torch.float64)


def bone_length_ratio(pred, true) -> torch.Tensor:
    """The predicted body's size against the truth's: the mean over bones of the ratio of their
    median lengths over time (1 is the true size)."""
    pred, true = _check(pred, true)
    c, p = torch.tensor(BONES).T
    lp = (pred[:, c] - pred[:, p]).norm(dim=-1).median(0).values
    lt = (true[:, c] - true[:, p]).norm(dim=-1).median(0).values
    ok = lt > 1e-6
    return (lp[ok] / lt[ok]).mean()
