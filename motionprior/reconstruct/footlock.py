"""Foot locking: a planted foot stays where it was put down (beyond the paper).

:func:`~motionprior.reconstruct.contact.remove_slip` moves the whole body, so it can only cancel
the planted feet's *common* slip. Noise in the 2D points also makes each foot jitter on its own,
which no rigid translation removes. :func:`lock_feet` pins every contact run of a foot to the
run's mean ground-plane position, moving the ankle and toe together (the foot keeps its shape and
its height) and re-solving the knee by two-bone inverse kinematics so that the thigh and shin keep
their lengths and their bend plane. The correction fades in and out over ``blend`` frames around
each run, so the foot never jumps.

Frames and units as in :mod:`~motionprior.reconstruct.contact`: ``joints3d`` ``(T, 20, 3)``
metres in the camera frame, ``contacts`` ``(T, 2)`` bool (left, right), ``up`` the world vertical
in camera coordinates.

Example:
    >>> import torch
    >>> from motionprior.reconstruct.contact import LEVEL_UP, skating
    >>> from motionprior.synth import generate_motion
    >>> import numpy as np
    >>> from motionprior.camera import to_camera
    >>> m = generate_motion("idle", num_frames=40, rng=np.random.default_rng(0))
    >>> cam = to_camera(torch.as_tensor(m.joints), torch.tensor(0.3))
    >>> noisy = cam + 0.01 * torch.randn(cam.shape, generator=torch.Generator().manual_seed(0), dtype=cam.dtype)
    >>> contacts = torch.ones(40, 2, dtype=torch.bool)
    >>> locked = lock_feet(noisy, contacts, fps=30.0)
    >>> skating(locked, contacts, 30.0) < 0.2 * skating(noisy, contacts, 30.0)
    True
"""

from __future__ import annotations

import torch

from ..errors import MotionPriorError
from ..skeleton import JOINT_INDEX
from .contact import LEVEL_UP, _check_contacts, _check_fps, _check_joints, _check_up, _ground_basis, _runs

#: ``(hip, knee, ankle, toe)`` of the (left, right) leg.
LEG_JOINTS = tuple(tuple(JOINT_INDEX[f"{s}_{n}"] for n in ("hip", "knee", "ankle", "toe")) for s in ("l", "r"))


def _run_offsets(ground: torch.Tensor, contact: torch.Tensor, blend: int) -> torch.Tensor:
    """``(T, 2)`` ground-plane offsets that pin each contact run of one foot.

    Args:
        ground: ``(T, 2)`` the foot's ground-plane position (mean of ankle and toe), metres.
        contact: ``(T,)`` bool.
    """
    T = ground.shape[0]
    offset = torch.zeros(T, 2, dtype=ground.dtype)
    weight = torch.zeros(T, dtype=ground.dtype)
    starts, lengths, values = _runs(contact)
    for a, n, v in zip(starts.tolist(), lengths.tolist(), values.tolist()):
        if not v or n < 2:
            continue
        b = a + n
        offset[a:b] = ground[a:b].mean(0) - ground[a:b]
        weight[a:b] = 1.0
        # fade the edge offsets out over ``blend`` frames on each side
        for k in range(1, blend + 1):
            f = 1.0 - k / (blend + 1)
            for t, edge in ((a - k, a), (b - 1 + k, b - 1)):
                if 0 <= t < T and f > weight[t]:
                    offset[t], weight[t] = f * offset[edge], f
    return offset


def _two_bone_knee(hip: torch.Tensor, knee: torch.Tensor, ankle: torch.Tensor,
                   new_ankle: torch.Tensor) -> torch.Tensor:
    """Knee positions ``(T, 3)`` that keep ``|knee - hip|`` and ``|ankle - knee|`` with the ankle
    at ``new_ankle``, bending in the plane the leg bent in before."""
    l1 = (knee - hip).norm(dim=-1)
    l2 = (ankle - knee).norm(dim=-1)
    reach = new_ankle - hip
    d = reach.norm(dim=-1).clamp(min=(l1 - l2).abs() + 1e-6, max=l1 + l2 - 1e-6)
    u = reach / reach.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    along = (l1 ** 2 - l2 ** 2 + d ** 2) / (2 * d)
    height = (l1 ** 2 - along ** 2).clamp_min(0).sqrt()
    bend = (knee - hip) - ((knee - hip) * u).sum(-1, keepdim=True) * u
    bend_norm = bend.norm(dim=-1, keepdim=True)
    straight = bend_norm[..., 0] < 1e-9  # a straight leg keeps its knee on the hip-ankle line
    bend = bend / bend_norm.clamp_min(1e-9)
    new = hip + along[..., None] * u + height[..., None] * bend
    return torch.where(straight[..., None], hip + along[..., None] * u, new)


def lock_feet(joints3d, contacts, fps: float, up=LEVEL_UP, *, blend: int = 3) -> torch.Tensor:
    """Pin planted feet in the ground plane and re-solve the knees (two-bone IK).

    Args:
        joints3d: ``(T, 20, 3)`` metres, camera frame.
        contacts: ``(T, 2)`` bool (left, right), e.g. from
            :func:`~motionprior.reconstruct.contact.detect_contacts`.
        fps: frames per second, > 0 (checked; the locking itself is per frame).
        up: ``(3,)`` world vertical in camera coordinates.
        blend: frames over which the correction fades in before and out after each run.

    Returns:
        ``(T, 20, 3)`` joints in the input's dtype; only knees, ankles and toes move.
    """
    j = _check_joints(joints3d)
    _check_fps(fps)
    u = _check_up(up)
    c = _check_contacts(contacts, j.shape[0])
    if isinstance(blend, bool) or not isinstance(blend, int) or blend < 0:
        raise MotionPriorError(f"blend must be an int >= 0 frames; got {blend!r}")
    x = j.detach().to(torch.float64).cpu().clone()
    basis = _ground_basis(u)  # (2, 3)
    for side, (hip, knee, ankle, toe) in enumerate(LEG_JOINTS):
        foot = 0.5 * (x[:, ankle] + x[:, toe])
        shift = _run_offsets(foot @ basis.T, c[:, side], blend) @ basis  # (T, 3)
        if not bool(shift.abs().gt(0).any()):
            continue
        new_ankle = x[:, ankle] + shift
        x[:, knee] = _two_bone_knee(x[:, hip], x[:, knee], x[:, ankle], new_ankle)
        x[:, ankle] = new_ankle
        x[:, toe] = x[:, toe] + shift
    return x.to(j.dtype)
