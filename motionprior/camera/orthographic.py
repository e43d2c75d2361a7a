"""The orthographic render ``R_{theta, s, v}`` of paper eq. (2), in pixel convention.

Frames and units:

* **world**: metres, Y up (snippets and :class:`~motionprior.Motion`);
* **camera**: metres, x right, y down, z away from the camera (right-handed, as OpenCV);
* **image**: pixels, u to the right, v down.

A world point ``X`` is rotated by ``theta`` about the vertical axis, turned into the camera frame
by ``C = diag(1, -1, -1)`` (so at ``theta = 0`` a body facing +Z faces the camera), optionally
tilted by a known camera ``pitch`` (about camera x) and ``roll`` (about camera z), and then
projected orthographically: ``(u, v) = s * (x_c, y_c) + (v_u, v_v)``. ``s`` is pixels per metre.

Every function that takes ``pitch, roll`` also takes ``tilt``: a ``(3, 3)`` or batched
``(..., 3, 3)`` rotation used in their place (the pinhole camera's per-window views,
:mod:`motionprior.camera.pinhole`, are tilts of this kind).

Example:
    >>> import torch
    >>> X = torch.tensor([[0.0, 1.0, 0.0]])                  # 1 m above the origin
    >>> project(X, theta=torch.tensor(0.0), scale=torch.tensor(100.0), offset=torch.tensor([320.0, 240.0]))
    tensor([[320., 140.]])
"""

from __future__ import annotations

import torch

_C = torch.tensor([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def yaw_matrix(theta: torch.Tensor) -> torch.Tensor:
    """Rotations about the world's vertical (Y) axis: ``(...) -> (..., 3, 3)``, radians."""
    c, s = torch.cos(theta), torch.sin(theta)
    z, o = torch.zeros_like(theta), torch.ones_like(theta)
    return torch.stack([torch.stack([c, z, s], -1), torch.stack([z, o, z], -1),
                        torch.stack([-s, z, c], -1)], -2)


def tilt_matrix(pitch: float | torch.Tensor = 0.0, roll: float | torch.Tensor = 0.0,
                dtype=torch.float32, device=None) -> torch.Tensor:
    """``(..., 3, 3)`` camera tilt: ``pitch`` about camera x (positive looks down), then ``roll``
    about the optical axis; radians (scalars give ``(3, 3)``, tensors of shape ``(...)`` a batch).

    Example:
        >>> tilt_matrix(torch.tensor([0.0, 0.3]), 0.0, dtype=torch.float64).shape
        torch.Size([2, 3, 3])
    """
    p = torch.as_tensor(pitch, dtype=dtype, device=device)
    r = torch.as_tensor(roll, dtype=dtype, device=device)
    p, r = torch.broadcast_tensors(p, r)
    cp, sp, cr, sr = torch.cos(p), torch.sin(p), torch.cos(r), torch.sin(r)
    one, zero = torch.ones_like(p), torch.zeros_like(p)
    Rx = torch.stack([torch.stack([one, zero, zero], -1), torch.stack([zero, cp, -sp], -1),
                      torch.stack([zero, sp, cp], -1)], -2)
    Rz = torch.stack([torch.stack([cr, -sr, zero], -1), torch.stack([sr, cr, zero], -1),
                      torch.stack([zero, zero, one], -1)], -2)
    return Rz @ Rx


def _tilt(pitch, roll, tilt, like: torch.Tensor) -> torch.Tensor:
    """The tilt to use: ``tilt`` if given (as ``like``'s dtype), else :func:`tilt_matrix`."""
    if tilt is not None:
        return tilt.to(dtype=like.dtype, device=like.device)
    return tilt_matrix(pitch, roll, dtype=like.dtype, device=like.device)


def world_to_camera(theta: torch.Tensor, pitch=0.0, roll=0.0, *, tilt: torch.Tensor | None = None) -> torch.Tensor:
    """``(..., 3, 3)`` rotation taking world vectors to camera vectors for yaw ``theta (...)``:
    ``tilt @ C @ yaw(theta)``, the tilt from ``pitch`` and ``roll`` unless ``tilt`` is given."""
    T = _tilt(pitch, roll, tilt, theta)
    return T @ _C.to(theta) @ yaw_matrix(theta)


def to_camera(points: torch.Tensor, theta: torch.Tensor, pitch=0.0, roll=0.0, *,
              tilt: torch.Tensor | None = None) -> torch.Tensor:
    """Rotate world points ``(..., N, 3)`` into the camera frame (metres, no translation)."""
    R = world_to_camera(theta, pitch, roll, tilt=tilt)
    return points @ R.transpose(-1, -2)


def camera_to_world(points, pitch=0.0, roll=0.0) -> torch.Tensor:
    """Camera-frame points ``(..., N, 3)`` (metres, x right, y down, z away) to the world
    (metres, Y up) of a camera at yaw 0 with the known ``pitch`` and ``roll`` (radians):
    the inverse of :func:`to_camera` at ``theta = 0``, so the ground stays level when the
    camera looked down. Returns float64.

    Example:
        >>> import torch
        >>> X = torch.tensor([[0.3, 1.0, -0.2]], dtype=torch.float64)
        >>> cam = to_camera(X, torch.tensor(0.0, dtype=torch.float64), pitch=0.2)
        >>> torch.allclose(camera_to_world(cam, pitch=0.2), X)
        True
    """
    x = torch.as_tensor(points, dtype=torch.float64)
    return x @ world_to_camera(torch.zeros((), dtype=torch.float64), pitch, roll)   # rows: R^T x


def project(points: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor,
            pitch=0.0, roll=0.0, *, tilt: torch.Tensor | None = None) -> torch.Tensor:
    """Render world points to pixels.

    Args:
        points: ``(..., N, 3)`` world points, metres, Y up.
        theta: ``(...)`` yaw about the vertical axis, radians.
        scale: ``(...)`` pixels per metre.
        offset: ``(..., 2)`` image translation ``(v_u, v_v)``, pixels.
        pitch, roll: known camera tilt, radians.
        tilt: ``(3, 3)`` or ``(..., 3, 3)``: a tilt rotation used instead of ``pitch, roll``.

    Returns:
        ``(..., N, 2)`` pixels (u right, v down).
    """
    cam = to_camera(points, theta, pitch, roll, tilt=tilt)
    return scale[..., None, None] * cam[..., :2] + offset[..., None, :]


def projection_matrix(theta: torch.Tensor, scale: torch.Tensor, pitch=0.0, roll=0.0, *,
                      tilt: torch.Tensor | None = None) -> torch.Tensor:
    """``(..., 2, 3)``: the linear part of :func:`project` for one point."""
    return scale[..., None, None] * world_to_camera(theta, pitch, roll, tilt=tilt)[..., :2, :]
