"""Analytic two-bone leg IK and the pelvis height that keeps planted feet reachable.

The pelvis height is the planned height, lowered where a grounded ankle target (landing, flat or
heel rise) would be out of reach of a slightly bent leg. The shortfall is widened and smoothed
over a short window (a running max, then a raised-cosine average, which never undercuts it), so
the pelvis sinks smoothly before a heel strike and the planned height is kept exactly wherever
nothing is out of reach (e.g. a jump's flight). In the air a foot that the leg cannot reach is
approached as closely as possible.

The knee lies in the plane of the hip-ankle line and the foot's heading, pointing forwards, so it
never bends backwards; hip and ankle angles are read back from the resulting bone frames.

Example:
    >>> import numpy as np
    >>> from motionprior.synth.body import random_body
    >>> b = random_body(np.random.default_rng(0))
    >>> hip = np.array([[0.1, b.pelvis_height - b.hip_drop, 0.0]])
    >>> R, knee = two_bone(b, hip, hip + [0, -0.8 * (b.thigh + b.shin), 0.1], np.array([[0, 0, 1.0]]))
    >>> R.shape, bool(0 < knee[0] < np.pi)
    ((1, 3, 3), True)
"""

from __future__ import annotations

import numpy as np

from .body import Body, Pose, root_rotation
from .curves import smoothstep
from .feet import FootTrack, foot_rotation
from .rotations import rot_x, swing_twist_angles

_SIDES = (1.0, -1.0)
#: Least knee flexion of a swinging leg, radians (a soft floor: real knees stay a little bent).
SWING_KNEE_FLOOR = np.radians(5.0)
_KNEE_SOFTNESS = np.radians(1.5)
_FREE_RAMP = 0.08  # seconds after lift-off (and before landing) over which the floor fades in


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def _hip_offsets(body: Body, R0: np.ndarray) -> np.ndarray:
    """``(T, 2, 3)`` hip joints relative to the pelvis point, world frame."""
    local = np.array([[s * body.hip_half_width, -body.hip_drop, 0.0] for s in _SIDES])
    return np.einsum("tij,kj->tki", R0, local)


def _dilate_smooth(x: np.ndarray, radius: int) -> np.ndarray:
    """A smooth curve ``>= x``: a running max over ``2 radius + 1`` frames, then a raised-cosine
    average over the same window (an average of window maxima never drops below the centre)."""
    if radius < 1 or len(x) < 2:
        return x.copy()
    pad = np.pad(x, radius, mode="edge")
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * radius + 1)
    dil = np.pad(win.max(axis=-1), radius, mode="edge")
    w = 0.5 * (1 + np.cos(np.pi * np.arange(-radius, radius + 1) / (radius + 1)))
    return np.lib.stride_tricks.sliding_window_view(dil, 2 * radius + 1) @ (w / w.sum())


def pelvis_height(body: Body, pose: Pose, tracks: tuple[FootTrack, FootTrack], fps: float,
                  window: float = 0.1) -> np.ndarray:
    """``(T,)`` pelvis height: ``pose.root_pos[:, 1]``, lowered where a grounded foot is out of reach.

    The shortfall is spread smoothly over about ``window`` seconds either side, so the pelvis
    starts sinking before a heel strike instead of dropping at it.
    """
    R0 = root_rotation(pose.root)
    off = _hip_offsets(body, R0)
    ankle = np.stack([tr.ankle for tr in tracks], axis=1)
    dh = np.linalg.norm(ankle[..., [0, 2]] - pose.root_pos[:, None, [0, 2]] - off[..., [0, 2]],
                        axis=-1)
    reach = body.leg_reach * 0.998
    limit = ankle[..., 1] - off[..., 1] + np.sqrt(np.maximum(reach**2 - dh**2, 0.0))
    grounded = np.stack([tr.swing_time <= 0 for tr in tracks], axis=1)
    deficit = np.where(grounded, pose.root_pos[:, 1:2] - limit, 0.0).max(axis=1)
    lower = _dilate_smooth(np.maximum(deficit, 0.0), max(1, int(round(window * fps))))
    return pose.root_pos[:, 1] - lower


def two_bone(body: Body, hip: np.ndarray, ankle: np.ndarray, pole: np.ndarray,
             free: np.ndarray | None = None):
    """Thigh frames ``(n, 3, 3)`` (world) and knee flexion ``(n,)`` reaching ``ankle`` from ``hip``.

    ``pole`` ``(n, 3)`` is the direction the knee should point to. Targets out of reach are
    approached along the hip-ankle line. Where ``free`` (``(n,)`` in [0, 1]) is positive, the knee
    is kept softly above :data:`SWING_KNEE_FLOOR` instead of snapping straight (a foot in the air
    may then stop a little short of its target).
    """
    a, b = body.thigh, body.shin
    D = ankle - hip
    d = np.clip(np.linalg.norm(D, axis=-1), abs(a - b) + 0.05 * min(a, b), body.leg_reach)
    knee = np.arccos(np.clip((d**2 - a**2 - b**2) / (2 * a * b), -1.0, 1.0))
    if free is not None:
        soft = SWING_KNEE_FLOOR + _KNEE_SOFTNESS * np.logaddexp(
            0.0, (knee - SWING_KNEE_FLOOR) / _KNEE_SOFTNESS)
        knee = knee + free * (soft - knee)
    # the rest leg bent by `knee` reaches v0; match its (axis, knee-direction) frame to the world's
    v0 = np.stack([np.zeros_like(knee), -a - b * np.cos(knee), -b * np.sin(knee)], axis=-1)
    e1 = _unit(v0)
    e2 = _unit(np.array([0.0, 0.0, 1.0]) - e1[:, 2:3] * e1)
    f1 = _unit(D)
    f2 = _unit(pole - np.sum(pole * f1, axis=-1, keepdims=True) * f1)
    E = np.stack([e1, e2, np.cross(e1, e2)], axis=-1)
    F = np.stack([f1, f2, np.cross(f1, f2)], axis=-1)
    return F @ np.swapaxes(E, -1, -2), knee


def solve_legs(body: Body, pose: Pose, tracks: tuple[FootTrack, FootTrack]) -> None:
    """Fill ``pose.hip``, ``pose.knee`` and ``pose.ankle`` so the feet follow ``tracks``.

    ``pose.root_pos`` (including its final height) and ``pose.root`` must already be set.
    """
    R0 = root_rotation(pose.root)
    hips = pose.root_pos[:, None] + _hip_offsets(body, R0)
    for k, (side, tr) in enumerate(zip(_SIDES, tracks)):
        R_foot = foot_rotation(tr.yaw, tr.pitch)
        pole = np.stack([np.sin(tr.yaw), np.zeros_like(tr.yaw), np.cos(tr.yaw)], axis=-1)
        free = smoothstep(tr.swing_time / _FREE_RAMP)
        R_thigh, knee = two_bone(body, hips[:, k], tr.ankle, pole, free)
        ax, az, tw = swing_twist_angles(np.swapaxes(R0, -1, -2) @ R_thigh)
        pose.hip[:, k] = np.stack([-ax, side * az, -side * tw], axis=-1)
        pose.knee[:, k] = knee
        R_shin = R_thigh @ rot_x(knee)
        ax, az, tw = swing_twist_angles(np.swapaxes(R_shin, -1, -2) @ R_foot)
        pose.ankle[:, k] = np.stack([-ax, -side * az, -side * tw], axis=-1)
