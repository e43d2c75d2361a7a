"""Foot trajectories from a footstep plan: planted stances joined by smooth swings.

A foot's plan is a time-ordered list of :class:`Stance`. During one stance the foot

1. lands: from ``t_land`` to ``t_flat`` it pivots down to flat about the heel (heel strike,
   ``land_pitch < 0``, toes up) or about the toe (``land_pitch > 0``, e.g. landing a jump);
2. is flat and planted from ``t_flat`` to ``t_lift``: the ankle sits exactly at ``pos`` and the
   toe on the floor (this is the foot contact reported in ``Motion.meta["contacts"]``);
3. rolls over the toe from ``t_lift`` to ``t_off``, the heel rising to ``off_pitch``.

Between stances the ankle follows a cubic Hermite curve whose end positions and velocities match
the pivots, so the whole trajectory is C1, plus a lift bump; the swing is laid out in the world
or, for jumps, relative to the pelvis. Pitch is the foot's rotation about its own left axis,
positive when the heel is up.

Example:
    >>> import numpy as np
    >>> from motionprior.synth.body import random_body
    >>> body = random_body(np.random.default_rng(0))
    >>> still = Stance(np.array([0.1, body.ankle_height, 0.0]), 0.0, -1e6, -1e6, 1e6, 1e6)
    >>> track = foot_track(body, np.linspace(0, 1, 4), [still], lambda t: np.zeros((len(t), 3)))
    >>> bool(track.flat.all()), track.ankle.shape
    (True, (4, 3))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .body import Body
from .curves import bump, ease_in, ease_out, hermite, smoothstep
from .rotations import rot_x, rot_y

#: Pivot speed at toe-off / first touch, relative to the pivot's mean speed: the foot is still
#: turning when it leaves (or reaches) the floor, which keeps its swing continuous.
PIVOT_SLOPE = 0.6
PelvisFn = Callable[[np.ndarray], np.ndarray]  # (n,) seconds -> (n, 3) planned pelvis position


@dataclass
class Stance:
    """One planted step of one foot (times in seconds, ``t_land <= t_flat <= t_lift <= t_off``).

    Attributes:
        pos: ``(3,)`` ankle position while flat (``y = ankle_height``).
        yaw: heading of the foot, radians (``0`` points the toes along +Z).
        land_pitch, off_pitch: foot pitch when it first touches / last leaves the floor.
        lift: extra ankle height at the peak of the following swing, metres.
        lift_peak: where in the following swing that peak falls, in (0, 1).
        swing_in_pelvis_frame: lay the following swing out relative to the pelvis (jumps).
    """

    pos: np.ndarray
    yaw: float
    t_land: float
    t_flat: float
    t_lift: float
    t_off: float
    land_pitch: float = 0.0
    off_pitch: float = 0.0
    lift: float = 0.05
    lift_peak: float = 0.5
    swing_in_pelvis_frame: bool = False


@dataclass
class FootTrack:
    """Per-frame foot targets: ``ankle (T, 3)``, ``yaw (T,)``, ``pitch (T,)``, ``flat (T,)``
    planted flags, and ``swing_time (T,)``: seconds to the nearer end of the current swing
    (``0`` while on the ground)."""

    ankle: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    flat: np.ndarray
    swing_time: np.ndarray


def foot_rotation(yaw: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` world orientation of a foot."""
    return rot_y(yaw) @ rot_x(pitch)


def _drot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[0.0, 0.0, 0.0], [0.0, -s, -c], [0.0, c, -s]])


def _pivot_offset(body: Body, pitch: float) -> np.ndarray:
    # the pivot is the heel for a toes-up pitch and the toe otherwise
    return body.heel_offset if pitch < 0 else body.toe_offset


def _pivot_ankle(st: Stance, body: Body, pitch: np.ndarray, pivot_pitch: float) -> np.ndarray:
    """Ankle ``(n, 3)`` while the foot rotates about its heel or toe, which stays put."""
    o = _pivot_offset(body, pivot_pitch)
    Ry = rot_y(st.yaw)
    anchor = st.pos + Ry @ o
    return anchor - np.einsum("ij,njk,k->ni", Ry, rot_x(pitch), o)


def pivot_shift(body: Body, pitch: float) -> np.ndarray:
    """``(3,)`` ankle displacement from its flat position when the foot is pitched by ``pitch``
    about its heel (``pitch < 0``) or toe, for a foot facing +Z."""
    st = Stance(np.zeros(3), 0.0, 0.0, 0.0, 0.0, 0.0)
    return _pivot_ankle(st, body, np.array([pitch]), pitch)[0]


def _pivot_velocity(st: Stance, body: Body, pitch: float, rate: float) -> np.ndarray:
    o = _pivot_offset(body, pitch)
    return -rot_y(st.yaw) @ _drot_x(pitch) @ o * rate


def _lift_state(st: Stance, body: Body):
    """Ankle position, velocity, pitch and pitch rate at toe-off."""
    dur = st.t_off - st.t_lift
    if dur <= 1e-9 or st.off_pitch == 0.0:
        return st.pos.copy(), np.zeros(3), 0.0, 0.0
    rate = PIVOT_SLOPE * st.off_pitch / dur  # slope of ease_in at its end
    pos = _pivot_ankle(st, body, np.array([st.off_pitch]), st.off_pitch)[0]
    return pos, _pivot_velocity(st, body, st.off_pitch, rate), st.off_pitch, rate


def _land_state(st: Stance, body: Body):
    """Ankle position, velocity, pitch and pitch rate at first touch."""
    dur = st.t_flat - st.t_land
    if dur <= 1e-9 or st.land_pitch == 0.0:
        return st.pos.copy(), np.zeros(3), 0.0, 0.0
    rate = -PIVOT_SLOPE * st.land_pitch / dur  # slope of ease_out at its start
    pos = _pivot_ankle(st, body, np.array([st.land_pitch]), st.land_pitch)[0]
    return pos, _pivot_velocity(st, body, st.land_pitch, rate), st.land_pitch, rate


def _pelvis_velocity(pelvis: PelvisFn, t: float) -> np.ndarray:
    h = 1e-4
    p = pelvis(np.array([t - h, t + h]))
    return (p[1] - p[0]) / (2 * h)


def _swing(body, t, a: Stance, b: Stance, pelvis: PelvisFn):
    """Ankle, yaw and pitch of the swing from stance ``a`` to stance ``b`` at times ``t``."""
    p0, v0, q0, r0 = _lift_state(a, body)
    p1, v1, q1, r1 = _land_state(b, body)
    t0, t1 = a.t_off, b.t_land
    dur = max(t1 - t0, 1e-6)
    if a.swing_in_pelvis_frame:
        p0, v0 = p0 - pelvis(np.array([t0]))[0], v0 - _pelvis_velocity(pelvis, t0)
        p1, v1 = p1 - pelvis(np.array([t1]))[0], v1 - _pelvis_velocity(pelvis, t1)
    u = np.clip((t - t0) / dur, 0.0, 1.0)
    ankle = hermite(u[:, None], p0, v0 * dur, p1, v1 * dur)
    ankle[:, 1] += a.lift * bump(u, a.lift_peak)
    if a.swing_in_pelvis_frame:
        ankle = ankle + pelvis(t)
    turn = (b.yaw - a.yaw + np.pi) % (2 * np.pi) - np.pi
    yaw = a.yaw + turn * smoothstep(u)
    pitch = hermite(u, q0, r0 * dur, q1, r1 * dur)
    swing_time = np.minimum(t - t0, t1 - t)
    return ankle, yaw, pitch, swing_time


def foot_track(body: Body, t: np.ndarray, stances: Sequence[Stance], pelvis: PelvisFn) -> FootTrack:
    """Evaluate one foot's plan at frame times ``t`` (``(T,)`` seconds).

    Frames before the first stance or after the last are held at that stance, flat.
    """
    t = np.asarray(t, np.float64)
    T = len(t)
    ankle, yaw = np.zeros((T, 3)), np.zeros(T)
    pitch, swing_time = np.zeros(T), np.zeros(T)
    flat = np.zeros(T, bool)
    done = np.zeros(T, bool)
    for k, st in enumerate(stances):
        first, last = k == 0, k == len(stances) - 1
        land = (t >= st.t_land) & (t < st.t_flat)
        flat_k = (((t >= st.t_flat) | (first & (t < st.t_land)))
                  & ((t <= st.t_lift) | (last & (t > st.t_off))))
        lift = (t > st.t_lift) & (t <= st.t_off)
        for mask, rel, ease, p_end in ((land, st.t_flat - st.t_land, None, st.land_pitch),
                                       (lift, st.t_off - st.t_lift, ease_in, st.off_pitch)):
            if mask.any():
                u = (t[mask] - (st.t_land if ease is None else st.t_lift)) / max(rel, 1e-9)
                p = (p_end * (1.0 - ease_out(u, PIVOT_SLOPE)) if ease is None
                     else p_end * ease(u, PIVOT_SLOPE))
                ankle[mask] = _pivot_ankle(st, body, p, p_end)
                pitch[mask], yaw[mask] = p, st.yaw
        ankle[flat_k], yaw[flat_k], flat[flat_k] = st.pos, st.yaw, True
        done |= land | flat_k | lift
        if not last:
            nxt = stances[k + 1]
            sw = (t > st.t_off) & (t < nxt.t_land) & ~done
            if sw.any():
                ankle[sw], yaw[sw], pitch[sw], swing_time[sw] = _swing(body, t[sw], st, nxt, pelvis)
                done |= sw
    return FootTrack(ankle, yaw, pitch, flat, swing_time)


def clear_floor(body: Body, track: FootTrack) -> None:
    """Raise a swinging ankle wherever its toe or virtual heel would dip below the floor."""
    R = foot_rotation(track.yaw, track.pitch)
    low = np.minimum((R @ body.toe_offset)[:, 1], (R @ body.heel_offset)[:, 1])
    dip = np.maximum(0.0, -(track.ankle[:, 1] + low))
    track.ankle[:, 1] += np.where(track.swing_time > 0, dip, 0.0)
