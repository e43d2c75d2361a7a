"""Pinhole geometry: rays, perspective projection, and the per-window views that keep the
paper's closed-form E-step under a perspective camera.

Frames and units as in :mod:`motionprior.camera.orthographic`: the camera frame is metres, x
right, y down, z away from the camera; the image is pixels, u right, v down; ``focal`` is in
pixels and ``center`` is the principal point ``(c_u, c_v)`` in pixels.

Why the closed form survives: a camera-frame point ``X_p = R x_p + t`` projects to
``u_p = f X_p / Z_p``. Let ``Z_c`` be the depth of the snippet's centroid (the mean of its
points, ``(R x)_c``). With every point's depth held fixed, ``u_p Z_p / Z_c`` is
``(f / Z_c) (R x_p)_xy + f t_xy / Z_c``: the orthographic render of eq. (2) with scale
``s = f / Z_c`` and offset ``v = f t_xy / Z_c``, linear in the snippet. So each window is
solved orthographically on points corrected by their depth ratio
``Z_p / Z_c = 1 + s ((R x_p)_z - (R x)_c) / f`` (:func:`undo_perspective`), and the depths are
updated from the snippet after every camera update of the EM; the snippet's origin is then at
depth ``t_z = f / s - (R x)_c`` (:func:`origin_depth`). The noise of a corrected point is
``Z_p / Z_c`` times the pixel noise; the solver keeps the pixel noise: about the centroid the
ratio is within a few per cent of 1 for a body seen from 2 m or more (about the snippet's
origin, on the floor below its pelvis, it would not be for a tilted camera).

The depth ratios are relative to the point the window's camera looks at. Each window is seen
through a *virtual view*: the camera rotated about its centre so that its optical axis passes
through the window's body (:func:`look_at`). There weak perspective is a good first guess (the
first E-step's), and the view's tilt is the camera's tilt composed with that rotation, so the
body's yaw stays a rotation about the world's vertical.

Example:
    >>> import torch
    >>> X = torch.tensor([[0.5, -0.2, 4.0]], dtype=torch.float64)
    >>> uv = perspective_project(X, 1000.0, (960.0, 540.0))
    >>> uv
    tensor([[1085.,  490.]], dtype=torch.float64)
    >>> torch.allclose(rays(uv, 1000.0, (960.0, 540.0)) * 4.0, X)
    True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from .orthographic import to_camera

#: Depth ratios ``Z_p / t_z`` are kept at or above this (a snippet far off its image cannot put a
#: point behind the camera).
MIN_DEPTH_RATIO = 0.2


def rays(points: torch.Tensor, focal: float, center) -> torch.Tensor:
    """``(..., 2)`` pixels -> ``(..., 3)`` rays ``((u - c_u) / f, (v - c_v) / f, 1)`` (camera frame,
    unit depth)."""
    c = torch.as_tensor(center, dtype=points.dtype, device=points.device)
    xy = (points - c) / focal
    return torch.cat([xy, torch.ones_like(xy[..., :1])], -1)


def perspective_project(points: torch.Tensor, focal: float, center) -> torch.Tensor:
    """Camera-frame points ``(..., 3)`` metres -> ``(..., 2)`` pixels, ``c + f (x, y) / z``. Depths
    are floored at 1 mm (points at or behind the lens have no image)."""
    c = torch.as_tensor(center, dtype=points.dtype, device=points.device)
    return c + focal * points[..., :2] / points[..., 2:].clamp_min(1e-3)


def look_at(direction: torch.Tensor) -> torch.Tensor:
    """``(..., 3, 3)`` rotations ``V`` that turn camera-frame ``direction (..., 3)`` onto the
    optical axis: ``V d = (0, 0, |d|)``. A pan about the camera's y axis, then a tilt about its
    x axis, so that a direction straight ahead gives the identity.

    Example:
        >>> import torch
        >>> d = torch.tensor([0.3, -0.2, 1.0], dtype=torch.float64)
        >>> V = look_at(d)
        >>> torch.allclose(V @ d, torch.tensor([0.0, 0.0, float(d.norm())], dtype=torch.float64))
        True
    """
    dx, dy, dz = direction.unbind(-1)
    a = torch.atan2(dx, dz)                                   # pan
    rho = torch.sqrt(dx * dx + dz * dz)
    b = torch.atan2(dy, rho)                                  # tilt
    ca, sa, cb, sb = torch.cos(a), torch.sin(a), torch.cos(b), torch.sin(b)
    one, zero = torch.ones_like(a), torch.zeros_like(a)
    pan = torch.stack([torch.stack([ca, zero, -sa], -1), torch.stack([zero, one, zero], -1),
                       torch.stack([sa, zero, ca], -1)], -2)  # about y by -a
    tilt = torch.stack([torch.stack([one, zero, zero], -1), torch.stack([zero, cb, -sb], -1),
                        torch.stack([zero, sb, cb], -1)], -2)  # about x by b
    return tilt @ pan


def view_points(points: torch.Tensor, focal: float, center, V: torch.Tensor) -> torch.Tensor:
    """Pixels ``(N, P, 2)`` of a pinhole camera as the virtual views ``V (N, 3, 3)`` see them:
    ``f (V r)_xy / (V r)_z`` (pixels at focal ``f``, principal point 0)."""
    r = rays(points, focal, center) @ V.transpose(-1, -2)
    return focal * r[..., :2] / r[..., 2:].clamp_min(1e-6)


def depth_ratios(x: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, focal, pitch=0.0, roll=0.0, *,
                 tilt: torch.Tensor | None = None) -> torch.Tensor:
    """``(B, P)``: each point's depth over its snippet's centroid depth, ``1 + s (z_p - z_c) / f``
    (floored at :data:`MIN_DEPTH_RATIO`); ``x (B, P, 3)`` world canonical metres, ``theta, scale
    (B,)``, ``focal`` pixels (a number or ``(B,)``)."""
    depth = to_camera(x, theta, pitch, roll, tilt=tilt)[..., 2]
    f = torch.as_tensor(focal, dtype=depth.dtype)
    f = f[:, None] if f.dim() == 1 else f
    return (1.0 + scale[:, None] * (depth - depth.mean(-1, keepdim=True)) / f).clamp_min(MIN_DEPTH_RATIO)


def origin_depth(x: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, focal, pitch=0.0, roll=0.0, *,
                 tilt: torch.Tensor | None = None) -> torch.Tensor:
    """``(...)`` metres: the depth of a snippet's canonical origin in its view, ``f / s - z_c``,
    for snippets ``x (..., P, 3)`` at ``theta, scale (...)`` (the module docstring)."""
    depth = to_camera(x, theta, pitch, roll, tilt=tilt)[..., 2]
    return focal / scale - depth.mean(-1)


def undo_perspective(points: torch.Tensor, x: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor,
                     focal: float, pitch=0.0, roll=0.0, *, tilt: torch.Tensor | None = None) -> torch.Tensor:
    """View points corrected by each point's depth ratio, so that an orthographic render of the
    snippet at scale ``s`` fits them (the module docstring).

    Args:
        points: ``(B, P, 2)`` virtual-view pixels (principal point 0).
        x: ``(B, P, 3)`` snippets, metres, world canonical frame; theta, scale ``(B,)``.
        focal: pixels. pitch, roll / tilt ``(B, 3, 3)``: the views' tilts.

    Returns:
        ``(B, P, 2)``: ``points *`` :func:`depth_ratios`.
    """
    return points * depth_ratios(x, theta, scale, focal, pitch, roll, tilt=tilt)[..., None]


@dataclass(frozen=True)
class WindowViews:
    """The virtual views of ``N`` windows of a pinhole camera.

    Attributes:
        rotation: ``(N, 3, 3)`` ``V_n``, camera frame -> view frame.
        tilt: ``(N, 3, 3)`` ``V_n @ tilt(pitch, roll)``: the tilt the orthographic solver uses.
        points: ``(N, P, 2)`` each window's points in its view (pixels at ``focal``,
            principal point 0); missing points are 0.
        focal: pixels.
    """

    rotation: torch.Tensor
    tilt: torch.Tensor
    points: torch.Tensor
    focal: float

    @classmethod
    def of(cls, y: torch.Tensor, mask: torch.Tensor, focal: float, center, camera_tilt: torch.Tensor,
           frames: int) -> "WindowViews":
        """Views looking at each window's observed points.

        Args:
            y: ``(N, L * J, 2)`` pixels; mask: ``(N, L * J)`` bool.
            focal, center: the camera's intrinsics (pixels).
            camera_tilt: ``(3, 3)`` the camera's tilt (world -> camera without the yaw).
            frames: ``L``, frames per window (the view looks at the middle frame's points).
        """
        N, P, _ = y.shape
        J = P // frames
        m = mask.to(y.dtype).reshape(N, frames, J)
        mid = torch.zeros(frames, dtype=y.dtype, device=y.device)
        mid[frames // 2] = 1.0
        # the middle frame's points where it has any, else all the window's
        wt = torch.where(m[:, frames // 2].sum(-1)[:, None, None] > 0, m * mid[None, :, None], m).reshape(N, P)
        r = rays(y, focal, center)
        r = r / r.norm(dim=-1, keepdim=True)
        d = (wt[..., None] * r).sum(1)
        d = torch.where(wt.sum(1, keepdim=True) > 0, d, torch.tensor([0.0, 0.0, 1.0], dtype=y.dtype))
        V = look_at(d)
        pts = torch.where(mask[..., None], view_points(y, focal, center, V), torch.zeros_like(y))
        return cls(V, V @ camera_tilt.to(y.dtype), pts, float(focal))


def focal_from_fov(fov_deg: float, image_size, axis: str = "horizontal") -> float:
    """The focal length (pixels) of a field of view (degrees) across ``axis`` of
    ``image_size = (W, H)``: ``horizontal``, ``vertical`` or ``diagonal``.

    Example:
        >>> round(focal_from_fov(90.0, (1920, 1080)))
        960
    """
    W, H = image_size
    extent = {"horizontal": W, "vertical": H, "diagonal": math.hypot(W, H)}[axis]
    return 0.5 * extent / math.tan(math.radians(fov_deg) / 2.0)


def fov_from_focal(focal: float, image_size, axis: str = "horizontal") -> float:
    """The field of view (degrees) across ``axis`` of a focal length (pixels)."""
    W, H = image_size
    extent = {"horizontal": W, "vertical": H, "diagonal": math.hypot(W, H)}[axis]
    return math.degrees(2.0 * math.atan(0.5 * extent / focal))


def default_focal(image_size) -> float:
    """The focal length the learned peers assume (WHAM, GVHMR, CLIFF): ``sqrt(W^2 + H^2)``
    pixels, a diagonal field of view of about 53 degrees."""
    W, H = image_size
    return math.hypot(W, H)
