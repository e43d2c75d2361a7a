"""Jumps in place or forward: crouch, push-off, ballistic flight, landing, recovery.

The pelvis is keyframed (position and velocity) at stand, crouch bottom, take-off, touch-down,
absorb bottom and stand again; between take-off and touch-down the cubic Hermite segment *is*
the free-fall parabola under ``g = 9.81 m/s^2``, since its end velocities are chosen to match.
Take-off and touch-down heights are where the legs are just extended onto the balls of the feet
(heel raised). In the air the feet follow the pelvis with a tuck.

Example:
    >>> import numpy as np
    >>> from motionprior.synth.body import random_body
    >>> from motionprior.synth.plan import Params, realize
    >>> rng = np.random.default_rng(0)
    >>> body, t = random_body(rng), np.arange(90) / 30.0
    >>> joints, contacts = realize(body, t, plan_jump(body, t, Params(rng, {})), 30.0)
    >>> bool((~contacts.any(axis=1)).any())  # some frames with both feet in the air
    True
"""

from __future__ import annotations

import numpy as np

from .body import Body, Pose
from .curves import keyframes
from .feet import Stance, pivot_shift
from .gait import G, forward, left
from .plan import Params, Performance, add_style_noise


def _takeoff_height(body: Body, ahead: float, lateral: float, pitch: float) -> float:
    """Pelvis height with the leg nearly straight onto a foot pitched by ``pitch`` whose flat
    ankle position is ``ahead`` metres in front of the pelvis."""
    shift = pivot_shift(body, pitch)
    dx = ahead + shift[2]
    reach = 0.985 * body.leg_reach
    return (body.ankle_height + shift[1] + body.hip_drop
            + np.sqrt(max(reach**2 - dx**2 - lateral**2, 0.04 * reach**2)))


def _sample(p: Params, body: Body) -> dict:
    u, r = p.uniform, p.rad
    scale = body.height / 1.72
    forward_jump = p.choice("jump_mode", ("in_place", "forward")) == "forward"
    return dict(
        v_h=u("jump_speed", 0.8, 2.0) if forward_jump else u("jump_speed", 0.0, 0.15),
        dip=u("crouch_time", 0.35, 0.55), push=u("push_time", 0.22, 0.32),
        flight=u("flight_time", 0.3, 0.5), absorb=u("absorb_time", 0.2, 0.35),
        recover=u("recover_time", 0.35, 0.6), rest=u("rest_time", 0.2, 1.0),
        depth=u("crouch_depth", 0.12 * scale, 0.28 * scale),
        depth2=u("absorb_depth", 0.08 * scale, 0.22 * scale),
        back=u("hips_back", 0.05 * scale, 0.12 * scale),
        back2=u("hips_back_landing", 0.04 * scale, 0.1 * scale),
        heel_rise=u("heel_rise_time", 0.1, 0.16), toe_off=r("toe_off_deg", 35, 55),
        land_pitch=r("landing_pitch_deg", 15, 30), land_time=u("landing_time", 0.06, 0.1),
        tuck=u("tuck", 0.05, 0.2), crouch_flex=r("crouch_trunk_deg", 20, 40),
        crouch_pitch=r("crouch_pelvis_deg", 15, 30), arm_back=r("arm_back_deg", 20, 45),
        arm_up=r("arm_up_deg", 70, 130),
        width=2 * body.hip_half_width * u("stance_width_ratio", 0.9, 1.5),
        toe_out=r("toe_out_deg", 5, 15),
    )


def _schedule(body: Body, j: dict, first: float, t_end: float):
    """Key times and pelvis keys ``(times, x, vx, y, vy)`` and foot positions per jump."""
    lateral = abs(0.5 * j["width"] - body.hip_half_width)
    stand = 0.99 * body.pelvis_height
    keys, feet_x, events = [], [0.0], []
    s, x = first, 0.0
    while s < t_end + 0.5 and len(events) < 6:
        vh, tf = j["v_h"], j["flight"]
        lean = 0.04 + 0.12 * vh
        t1, t2 = s + j["dip"], s + j["dip"] + j["push"]
        t3 = t2 + tf
        t4, t5 = t3 + j["absorb"], t3 + j["absorb"] + j["recover"]
        x_land = x + lean + vh * tf
        x_abs = x_land + 0.5 * vh * j["absorb"]
        x_feet = x_abs + j["back2"]
        y_to = _takeoff_height(body, -lean, lateral, j["toe_off"])
        y_l = _takeoff_height(body, x_feet - x_land, lateral, j["land_pitch"])
        v0 = (y_l - y_to) / tf + 0.5 * G * tf
        keys += [(s, x, 0.0, stand, 0.0), (t1, x - j["back"], 0.0, stand - j["depth"], 0.0),
                 (t2, x + lean, vh, y_to, v0), (t3, x_land, vh, y_l, v0 - G * tf),
                 (t4, x_abs, 0.0, stand - j["depth2"], 0.0), (t5, x_feet, 0.0, stand, 0.0)]
        events.append((s, t1, t2, t3, t4, t5))
        feet_x.append(x_feet)
        s, x = t5 + j["rest"], x_feet
    return np.array(keys), feet_x, events


def plan_jump(body: Body, t: np.ndarray, p: Params) -> Performance:
    """One or more jumps, in place or forward (``jump_mode``), with arm swing."""
    rng = p.rng
    j = _sample(p, body)
    heading = p.rad("heading_deg", 0, 360)
    start = np.array([p.uniform("start_x", -2, 2), 0.0, p.uniform("start_z", -2, 2)])
    t_end = float(t[-1]) if len(t) else 0.0
    keys, feet_x, events = _schedule(body, j, p.uniform("jump_start", -0.4, 0.6), t_end)
    kt = keys[:, 0]
    fwd, lft = forward(heading), left(heading)

    def pelvis(tt):
        tt = np.asarray(tt, np.float64)
        along = keyframes(tt, kt, keys[:, 1], keys[:, 2])
        c = start + along[:, None] * fwd
        c[:, 1] = keyframes(tt, kt, keys[:, 3], keys[:, 4])
        return c

    stances = ([], [])
    for k, side in enumerate((1.0, -1.0)):
        skew = rng.normal(0.0, 0.015, len(events))  # the feet never leave quite together
        for i, x in enumerate(feet_x):
            pos = start + fwd * x + lft * side * 0.5 * j["width"]
            pos[1] = body.ankle_height
            land = events[i - 1][3] + skew[i - 1] if i > 0 else -1e6
            off = events[i][2] + skew[i] if i < len(events) else 1e6
            stances[k].append(Stance(
                pos, heading + side * j["toe_out"], t_land=land,
                t_flat=land + j["land_time"] if i > 0 else land,
                t_lift=off - j["heel_rise"] if i < len(events) else off, t_off=off,
                land_pitch=j["land_pitch"] if i > 0 else 0.0, off_pitch=j["toe_off"],
                lift=j["tuck"], lift_peak=0.5, swing_in_pelvis_frame=True))

    # upper body keyed at stand, crouch, take-off, apex, touch-down, absorb, stand
    pose = Pose.zeros(len(t))
    times, arm_times, flex, pitch, arm, elbow = [], [], [], [], [], []
    for s, t1, t2, t3, t4, t5 in events:
        times += [s, t1, t2, 0.5 * (t2 + t3), t3, t4, t5]
        # the arms reach back before the crouch bottom and keep rising after take-off
        arm_times += [s, t1 - 0.25 * j["dip"], t2, 0.5 * (t2 + t3), t3, t4, t5]
        flex += [0.05, j["crouch_flex"], 0.05, 0.15, 0.2, 0.8 * j["crouch_flex"], 0.05]
        lean = 0.1 * j["v_h"]
        pitch += [0.05, j["crouch_pitch"], 0.08 + lean, 0.1, 0.15, 0.8 * j["crouch_pitch"], 0.05]
        arm += [0.0, -j["arm_back"], 0.7 * j["arm_up"], j["arm_up"], 0.6 * j["arm_up"], 0.35, 0.0]
        elbow += [0.25, 0.3, 0.25, 0.5, 0.6, 0.5, 0.25]
    flex_t = keyframes(t, times, flex)
    pose.root[:, 0] = heading
    pose.root[:, 1] = keyframes(t, times, pitch)
    pose.spine[:, 0, 0] = pose.spine[:, 1, 0] = 0.5 * flex_t
    pose.neck[:, 0] = -0.7 * (pose.root[:, 1] + flex_t) + p.rad("gaze_down_deg", 0, 15)
    pose.shoulder[:, :, 0] = keyframes(t, arm_times, arm)[:, None]
    pose.shoulder[:, :, 1] = p.rad("arm_abd_deg", 5, 15)
    pose.shoulder[:, :, 2] = p.rad("arm_rot_deg", 0, 20)
    pose.elbow[:] = keyframes(t, times, elbow)[:, None]
    add_style_noise(pose, rng, t, 0.8)
    p.values["jumps"] = len(events)
    return Performance(pose, pelvis, stances)
