"""Snippets: short windows of motion, canonicalised, flattened into vectors for the prior.

Vector layout: a snippet of ``L`` frames (default 11) of the ``J = 20`` body points is the
row-major flattening of a ``(L, J, 3)`` array, so element ``(t * J + j) * 3 + c`` is coordinate
``c`` (x, y, z) of joint ``j`` in frame ``t``; ``D = L * J * 3`` (660 by default). Coordinates are
metres in a canonical frame: Y up and unchanged (height above the floor), the middle frame's
pelvis at ``x = z = 0``, and rotated about Y so that the middle frame faces +Z (its left, from
the hips and shoulders, is +X).

Example:
    >>> import numpy as np, motionprior as mp
    >>> m = mp.Motion(np.random.default_rng(0).normal(size=(30, 20, 3)).astype("float32"), fps=30)
    >>> mp.make_snippets(m).shape
    torch.Size([20, 660])
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch

from .errors import MotionPriorError
from .motion import DEFAULT_FPS, Motion
from .skeleton import JOINT_INDEX, JOINT_NAMES, LR_SWAP, NUM_JOINTS

_L_HIP, _R_HIP = JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"]
_L_SH, _R_SH = JOINT_INDEX["l_shoulder"], JOINT_INDEX["r_shoulder"]
_PELVIS = JOINT_INDEX["pelvis"]


@dataclass(frozen=True)
class SnippetLayout:
    """How a snippet vector is laid out: ``length`` frames of ``joint_names`` at ``fps``."""

    length: int = 11
    fps: float = DEFAULT_FPS
    joint_names: tuple[str, ...] = JOINT_NAMES

    @property
    def dim(self) -> int:
        return self.length * len(self.joint_names) * 3

    def to_dict(self) -> dict:
        d = asdict(self)
        d["joint_names"] = list(self.joint_names)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "SnippetLayout":
        return cls(length=int(d["length"]), fps=float(d["fps"]), joint_names=tuple(d["joint_names"]))


def facing_frames(joints: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Unit left and forward directions of poses, from hips and shoulders.

    Args:
        joints: ``(..., J, 3)`` metres, Y up.

    Returns:
        ``(left, forward)``, each ``(..., 3)`` horizontal unit vectors, ``forward = left × up``.
    """
    across = (joints[..., _L_HIP, :] - joints[..., _R_HIP, :]) + (
        joints[..., _L_SH, :] - joints[..., _R_SH, :]
    )
    across = torch.stack([across[..., 0], torch.zeros_like(across[..., 0]), across[..., 2]], -1)
    norm = across.norm(dim=-1, keepdim=True)
    fallback = torch.tensor([1.0, 0.0, 0.0], dtype=joints.dtype, device=joints.device)
    left = torch.where(norm > 1e-8, across / norm.clamp_min(1e-8), fallback)
    forward = torch.stack([-left[..., 2], torch.zeros_like(left[..., 0]), left[..., 0]], -1)
    return left, forward


def canonicalize(windows: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Move windows to the canonical frame of their middle frame.

    Args:
        windows: ``(N, L, J, 3)`` metres, Y up.

    Returns:
        ``(canonical, rotation, offset)``: ``(N, L, J, 3)``; ``(N, 3, 3)`` rotations about Y with
        rows (left, up, forward); ``(N, 3)`` the removed horizontal offset (y = 0), so that
        ``canonical = (windows - offset) @ rotation.T``.
    """
    mid = windows[:, windows.shape[1] // 2]
    left, forward = facing_frames(mid)
    up = torch.zeros_like(left)
    up[:, 1] = 1.0
    rotation = torch.stack([left, up, forward], dim=1)
    offset = mid[:, _PELVIS].clone()
    offset[:, 1] = 0.0
    canonical = torch.einsum("nij,nlkj->nlki", rotation, windows - offset[:, None, None, :])
    return canonical, rotation, offset


def mirror_snippets(x: torch.Tensor, length: int | None = None) -> torch.Tensor:
    """Left-right mirror images of canonical snippets: swap sides and reflect x.

    Args:
        x: ``(N, D)`` snippet vectors (or ``(N, L, J, 3)``).

    Returns:
        the same shape; a canonical snippet stays canonical (its left is again +X).
    """
    shaped = x if x.dim() == 4 else x.reshape(x.shape[0], -1, NUM_JOINTS, 3)
    m = shaped[:, :, list(LR_SWAP)].clone()
    m[..., 0] = -m[..., 0]
    return m if x.dim() == 4 else m.reshape(x.shape)


def make_snippets(
    motion: Motion | torch.Tensor | np.ndarray,
    length: int = 11,
    stride: int = 1,
    *,
    mirror: bool = False,
    dtype: torch.dtype = torch.float32,
) -> torch.Tensor:
    """Cut a motion into canonical snippet vectors.

    Args:
        motion: a :class:`Motion`, or joints ``(T, J, 3)`` in metres, Y up.
        length: frames per snippet ``L`` (11 in the paper).
        stride: frames between the starts of consecutive snippets.
        mirror: also append the left-right mirror image of every snippet (augmentation).

    Returns:
        ``(N, D)`` with ``N = (T - L) // stride + 1`` (twice that with ``mirror``) and
        ``D = L * J * 3``; see the module docstring for the layout. ``N = 0`` when ``T < L``.

    Example:
        >>> import torch
        >>> make_snippets(torch.zeros(15, 20, 3), length=11, stride=2).shape
        torch.Size([3, 660])
    """
    joints = motion.joints if isinstance(motion, Motion) else motion
    joints = torch.as_tensor(np.asarray(joints) if not torch.is_tensor(joints) else joints)
    if joints.dim() != 3 or joints.shape[1:] != (NUM_JOINTS, 3):
        raise MotionPriorError(f"make_snippets expects joints (T, {NUM_JOINTS}, 3); got {tuple(joints.shape)}")
    if not (isinstance(length, int) and length >= 1 and isinstance(stride, int) and stride >= 1):
        raise MotionPriorError(f"length and stride must be positive ints; got length={length!r}, stride={stride!r}")
    joints = joints.to(torch.float64)
    T = joints.shape[0]
    if T < length:
        return torch.zeros(0, length * NUM_JOINTS * 3, dtype=dtype)
    windows = joints.unfold(0, length, stride).permute(0, 3, 1, 2)  # (N, L, J, 3)
    canonical, _, _ = canonicalize(windows)
    x = canonical.reshape(canonical.shape[0], -1)
    if mirror:
        x = torch.cat([x, mirror_snippets(x)], dim=0)
    return x.to(dtype)


def snippets_from_motions(
    motions: list[Motion], length: int = 11, stride: int = 1, *, mirror: bool = False,
    dtype: torch.dtype = torch.float32,
) -> torch.Tensor:
    """:func:`make_snippets` over many motions, concatenated: ``(N, D)``."""
    parts = [make_snippets(m, length, stride, mirror=mirror, dtype=dtype) for m in motions]
    if not parts:
        return torch.zeros(0, length * NUM_JOINTS * 3, dtype=dtype)
    return torch.cat(parts, dim=0)


def snippet_joints(x: torch.Tensor, length: int = 11) -> torch.Tensor:
    """Reshape ``(N, D)`` snippet vectors to ``(N, L, J, 3)`` joints."""
    return x.reshape(x.shape[0], length, -1, 3)
