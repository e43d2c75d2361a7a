"""Rotation matrices for the synthetic body, vectorised over leading axes (float64, radians).

Every 3-DOF joint of the body is a *swing-twist* rotation: a swing about a horizontal axis
(``ax`` about local x, ``az`` about local z, combined into one rotation vector ``(ax, 0, az)``)
after a twist ``tw`` about the local y axis, the bone's own axis. Unlike Euler angles this stays
smooth for every limb pose the generator uses (arm forward, arm to the side, arm overhead), and
:func:`swing_twist_angles` inverts it, which is how the leg IK reports hip and ankle angles.

Example:
    >>> import numpy as np
    >>> R = swing_twist(np.array([0.3]), np.array([-0.2]), np.array([0.5]))
    >>> [bool(np.allclose(a, b)) for a, b in zip(swing_twist_angles(R), (0.3, -0.2, 0.5))]
    [True, True, True]
"""

from __future__ import annotations

import numpy as np


def _axis_rotation(a: np.ndarray, i: int, j: int) -> np.ndarray:
    """``(..., 3, 3)`` rotation by ``a`` in the plane of axes ``i -> j`` (the third axis fixed)."""
    a = np.asarray(a, np.float64)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    R[..., 3 - i - j, 3 - i - j] = 1.0
    R[..., i, i], R[..., i, j] = c, -s
    R[..., j, i], R[..., j, j] = s, c
    return R


def rot_x(a: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` rotation by ``a`` about +x: +y turns towards +z."""
    return _axis_rotation(a, 1, 2)


def rot_y(a: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` rotation by ``a`` about +y (up): +z turns towards +x."""
    return _axis_rotation(a, 2, 0)


def rot_z(a: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` rotation by ``a`` about +z: +x turns towards +y."""
    return _axis_rotation(a, 0, 1)


def swing(ax: np.ndarray, az: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` rotation by the horizontal rotation vector ``(ax, 0, az)`` (Rodrigues)."""
    ax, az = np.broadcast_arrays(np.asarray(ax, np.float64), np.asarray(az, np.float64))
    theta = np.hypot(ax, az)
    safe = np.where(theta > 1e-12, theta, 1.0)
    kx, kz = ax / safe, az / safe
    s, c1 = np.sin(theta), 1.0 - np.cos(theta)
    R = np.zeros(ax.shape + (3, 3))
    # I + sin(t) K + (1 - cos(t)) K^2 with K the cross-product matrix of (kx, 0, kz)
    R[..., 0, 0] = 1.0 - c1 * kz * kz
    R[..., 0, 1] = -s * kz
    R[..., 0, 2] = c1 * kx * kz
    R[..., 1, 0] = s * kz
    R[..., 1, 1] = 1.0 - c1
    R[..., 1, 2] = -s * kx
    R[..., 2, 0] = c1 * kx * kz
    R[..., 2, 1] = s * kx
    R[..., 2, 2] = 1.0 - c1 * kx * kx
    return R


def swing_twist(ax: np.ndarray, az: np.ndarray, tw: np.ndarray) -> np.ndarray:
    """``swing(ax, az) @ rot_y(tw)``: twist about the bone axis first, then swing it."""
    return swing(ax, az) @ rot_y(tw)


def swing_twist_angles(R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`swing_twist` for swings below 180 degrees: ``(ax, az, tw)``."""
    d = -R[..., :, 1]  # where the bone axis -y goes
    sin_t = np.hypot(d[..., 0], d[..., 2])
    theta = np.arctan2(sin_t, -d[..., 1])
    # the swing axis is (-y) x d = (-dz, 0, dx), normalised
    scale = np.where(sin_t > 1e-12, theta / np.where(sin_t > 1e-12, sin_t, 1.0), 1.0)
    ax, az = -d[..., 2] * scale, d[..., 0] * scale
    rest = np.swapaxes(swing(ax, az), -1, -2) @ R
    tw = np.arctan2(rest[..., 0, 2], rest[..., 0, 0])
    return ax, az, tw
