"""Turning: stepping round on the spot, or walking a tight curve.

On the spot, the heading eases through the turn angle while the feet step alternately (the foot
on the side of the turn first), each landing under its hip for the heading the body is about to
have; the pelvis shifts its weight over the standing foot before each step and the head looks
into the turn. The curve mode is the walking gait of :mod:`.gait` on a path of constant turn
rate.

Example:
    >>> import numpy as np
    >>> from motionprior.synth.body import random_body
    >>> from motionprior.synth.plan import Params, realize
    >>> rng = np.random.default_rng(0)
    >>> body, t = random_body(rng), np.arange(60) / 30.0
    >>> perf = plan_turn(body, t, Params(rng, {"mode": "in_place"}))
    >>> realize(body, t, perf, 30.0)[0].shape
    (60, 20, 3)
"""

from __future__ import annotations

import numpy as np

from .body import Body, Pose
from .curves import bump, smoothstep
from .feet import Stance
from .gait import left, plan_gait
from .plan import Params, Performance, add_style_noise
from .standing import _hang_arms

_MAX_STEP_TURN = np.radians(40.0)  # heading change one step can take


def plan_turn(body: Body, t: np.ndarray, p: Params) -> Performance:
    """Turn on the spot (``mode="in_place"``) or walk a curve (``mode="curve"``)."""
    mode = p.choice("mode", ("in_place", "curve"))
    sign = 1.0 if p.choice("turn_dir", ("left", "right")) == "left" else -1.0
    if mode == "curve":
        return plan_gait(body, t, p, "walk", turn_rate=sign * p.rad("turn_rate_deg", 25, 70))
    return _turn_in_place(body, t, p, sign)


def _turn_in_place(body: Body, t: np.ndarray, p: Params, sign: float) -> Performance:
    u, r, rng = p.uniform, p.rad, p.rng
    heading0 = r("heading_deg", 0, 360)
    total = sign * r("turn_deg", 60, 270)
    center = np.array([u("start_x", -2, 2), 0.0, u("start_z", -2, 2)])
    interval, swing = u("step_interval", 0.45, 0.65), u("swing_fraction", 0.55, 0.75)
    swing *= interval
    # the heading eases in and out (peak rate 1.875x the mean): take enough steps for it
    steps = int(np.ceil(1.9 * abs(total) / _MAX_STEP_TURN)) + 1
    t0 = u("turn_start", -0.3, 1.0)
    span = steps * interval

    def heading(tt):
        return heading0 + total * smoothstep((np.asarray(tt) - t0) / span)

    width = 2 * body.hip_half_width * u("stance_width_ratio", 0.8, 1.3)
    toe_out, lift = r("toe_out_deg", 4, 12), u("lift", 0.03, 0.08)
    first = 0 if sign > 0 else 1  # step out with the foot on the side of the turn
    stances: tuple[list[Stance], list[Stance]] = ([], [])
    for k, side in enumerate((1.0, -1.0)):
        pos = center + left(heading0) * side * 0.5 * width
        pos[1] = body.ankle_height
        stances[k].append(Stance(pos, heading0 + side * toe_out, -1e6, -1e6, 1e6, 1e6))
    lift_off = []
    for i in range(steps):
        k = first if i % 2 == 0 else 1 - first
        side = 1.0 if k == 0 else -1.0
        t_off = t0 + i * interval
        t_land = t_off + swing
        th = float(heading(t_land + 0.5 * interval))
        pos = center + left(th) * side * 0.5 * width
        pos[1] = body.ankle_height
        prev = stances[k][-1]
        prev.t_off, prev.t_lift = t_off, t_off - 0.08
        prev.off_pitch, prev.lift = r("toe_off_deg", 5, 20), lift
        stances[k].append(Stance(pos, th + side * toe_out, t_land, t_land + 0.05, 1e6, 1e6,
                                 land_pitch=-r("heel_strike_deg", 0, 8)))
        lift_off.append((t_off, side))

    shift_amp = u("weight_shift", 0.02, 0.045)
    height = u("height_factor", 0.98, 0.995) * body.pelvis_height

    def pelvis(tt):
        tt = np.asarray(tt, np.float64)
        shift = np.zeros_like(tt)
        for t_off, side in lift_off:  # lean over the standing foot while the other swings
            shift -= side * shift_amp * bump((tt - t_off + 0.2) / (swing + 0.3))
        c = center + left(heading(tt)) * shift[:, None]
        c[:, 1] = height
        return c

    pose = Pose.zeros(len(t))
    rate = np.gradient(heading(t), t) if len(t) > 1 else np.zeros(len(t))
    pose.root[:, 0] = heading(t + 0.08)  # the pelvis leads the feet a little
    pose.neck[:, 2] = r("look_into_turn_deg", 10, 30) * np.tanh(rate / 1.5)
    pose.neck[:, 0] = r("gaze_down_deg", 0, 12)
    pose.spine[:, :, 2] = 0.15 * np.tanh(rate / 1.5)[:, None]
    _hang_arms(pose, p)
    pose.elbow[:] += 0.3 * np.abs(np.tanh(rate / 1.5))[:, None]
    add_style_noise(pose, rng, t, 0.8)
    p.values["steps"] = steps
    return Performance(pose, pelvis, stances)
