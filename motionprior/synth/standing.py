"""Motions on the spot with both feet planted: idle sway, waving, reaching towards the camera.

The feet stand still for the whole motion; the pelvis sways and shifts its weight slowly over
them, and the legs follow by IK. Arm gestures blend a hanging pose into a raised pose with an
envelope (raise, hold or wave, lower) built from keyframes.

Example:
    >>> import numpy as np
    >>> from motionprior.synth.body import random_body
    >>> from motionprior.synth.plan import Params, realize
    >>> rng = np.random.default_rng(0)
    >>> body, t = random_body(rng), np.arange(30) / 30.0
    >>> joints, contacts = realize(body, t, plan_idle(body, t, Params(rng, {})), 30.0)
    >>> bool(contacts.all())
    True
"""

from __future__ import annotations

import numpy as np

from .body import Body, Pose, limb_swing
from .curves import keyframes, smooth_noise
from .feet import Stance
from .gait import forward, left
from .plan import Params, Performance, add_style_noise

_LEFT_RIGHT = ("left", "right")


def _stand(body: Body, t: np.ndarray, p: Params, sway_scale: float = 1.0):
    """Pose with a swaying pelvis over two planted feet, arms hanging; ``(pose, pelvis, stances,
    heading)``."""
    rng, u, r = p.rng, p.uniform, p.rad
    heading = r("heading_deg", 0, 360)
    start = np.array([u("start_x", -2, 2), 0.0, u("start_z", -2, 2)])
    width = 2 * body.hip_half_width * u("stance_width_ratio", 0.8, 1.6)
    stagger, toe_out = u("stagger", -0.08, 0.08), r("toe_out_deg", 4, 15)
    stances = []
    for side in (1.0, -1.0):
        pos = start + left(heading) * side * 0.5 * width + forward(heading) * side * 0.5 * stagger
        pos[1] = body.ankle_height
        stances.append([Stance(pos, heading + side * toe_out, -1e6, -1e6, 1e6, 1e6)])
    sway = u("sway", 0.01, 0.04) * sway_scale
    height = u("height_factor", 0.985, 0.997) * body.pelvis_height
    phase = rng.uniform(0, 2 * np.pi, 3)
    freq = rng.uniform(0.08, 0.3, 3)

    def lateral(tt):
        # slow weight shifts: one dominant wave plus a little drift
        return sway * (0.75 * np.sin(2 * np.pi * freq[0] * tt + phase[0])
                       + 0.25 * np.sin(2 * np.pi * freq[1] * tt + phase[1]))

    def pelvis(tt):
        tt = np.asarray(tt, np.float64)
        fwd = 0.25 * sway * np.sin(2 * np.pi * freq[2] * tt + phase[2])
        c = start + left(heading) * lateral(tt)[:, None] + forward(heading) * fwd[:, None]
        c = np.broadcast_to(c, (len(tt), 3)).copy()
        c[:, 1] = height
        return c

    pose = Pose.zeros(len(t))
    shift = lateral(t) / max(0.5 * width, 0.05)
    pose.root[:, 0] = heading + smooth_noise(rng, t, np.radians(5.0))
    pose.root[:, 2] = np.radians(4.0) * shift  # the unloaded hip drops
    pose.spine[:, :, 1] = -0.4 * pose.root[:, 2:3]  # the trunk stays upright
    pose.spine[:, 1, 0] = r("posture_deg", -2, 6)
    look = r("look_around_deg", 5, 30)
    pose.neck[:, 2] = smooth_noise(rng, t, look, freq=(0.05, 0.3))
    pose.neck[:, 0] = smooth_noise(rng, t, 0.4 * look, freq=(0.05, 0.3)) + r("gaze_down_deg", 0, 12)
    _hang_arms(pose, p)
    return pose, pelvis, tuple(stances), heading


def _hang_arms(pose: Pose, p: Params) -> None:
    r = p.rad
    flex, abd = r("arm_flex_deg", -4, 8), r("arm_abd_deg", 3, 10)
    rot, elbow = r("arm_rot_deg", 0, 20), r("elbow_deg", 8, 25)
    pose.shoulder[:] = np.array([flex, abd, rot])
    pose.elbow[:] = elbow


def _forearm_twist(flex, abd, side: float, target) -> np.ndarray:
    """Axial shoulder rotation ``(T,)`` that turns the elbow's bending plane towards ``target``
    (a direction in the chest frame), so a flexed forearm points that way."""
    R = limb_swing(flex, abd, side)
    tw = np.arctan2(R[..., :, 0] @ target, R[..., :, 2] @ target)
    return -side * np.unwrap(tw)


def _envelope(t, start: float, rise: float, hold: float, fall: float) -> np.ndarray:
    return keyframes(t, [start, start + rise, start + rise + hold, start + rise + hold + fall],
                     [0.0, 1.0, 1.0, 0.0])


def _gesture_times(p: Params, duration: float):
    """Start, raise, hold and lower times of a gesture, seconds (it may start before the clip)."""
    u = p.uniform
    return (u("gesture_start", -0.8, max(0.2, 0.3 * duration)), u("raise_time", 0.5, 0.9),
            u("hold_time", 1.5, 4.0), u("lower_time", 0.5, 0.9))


def _wave_style(p: Params, style: str) -> dict:
    """The raised pose and waving amplitudes (angles in radians), shared by both arms."""
    r = p.rad
    if style == "hello":  # forearm up, waving from the elbow
        return dict(flex=r("wave_flex_deg", 10, 35), abd=r("wave_abd_deg", 70, 100),
                    elbow=r("wave_elbow_deg", 85, 115), elbow_amp=r("wave_amp_deg", 15, 30),
                    abd_amp=r("wave_shoulder_amp_deg", 0, 8), wrist_amp=r("wave_wrist_amp_deg", 5, 20),
                    target=np.array([0.0, 1.0, 0.2]))
    amp = r("wave_amp_deg", 10, 25)  # overhead: the whole arm sways above the head
    return dict(flex=r("wave_flex_deg", 0, 25), abd=r("wave_abd_deg", 130, 155),
                elbow=r("wave_elbow_deg", 10, 35), elbow_amp=0.3 * amp, abd_amp=amp,
                wrist_amp=r("wave_wrist_amp_deg", 5, 20), target=np.array([-1.0, 0.4, 0.0]))


def _wave_arm(pose: Pose, k: int, w: dict, env: np.ndarray, osc: np.ndarray) -> None:
    """Blend arm ``k`` from its hanging pose into the waving pose ``w`` by ``env`` ``(T,)``."""
    side = 1.0 if k == 0 else -1.0
    flex = np.full(env.shape, w["flex"])
    abd = w["abd"] + w["abd_amp"] * osc
    target = w["target"] * np.array([side, 1.0, 1.0])  # mirror "towards the head"
    rot = _forearm_twist(flex, abd, side, target / np.linalg.norm(target))
    e = env[:, None]
    pose.shoulder[:, k] = (1 - e) * pose.shoulder[:, k] + e * np.stack([flex, abd, rot], axis=-1)
    pose.elbow[:, k] = (1 - env) * pose.elbow[:, k] + env * (w["elbow"] + w["elbow_amp"] * osc)
    pose.wrist[:, k, 0] += env * w["wrist_amp"] * osc


def _wave(body: Body, t: np.ndarray, p: Params, both: bool) -> Performance:
    pose, pelvis, stances, _ = _stand(body, t, p)
    duration = float(t[-1]) if len(t) else 0.0
    style = p.choice("wave_style", ("hello", "overhead"))
    w = _wave_style(p, style)
    start, rise, hold, fall = _gesture_times(p, duration)
    env = _envelope(t, start, rise, hold, fall)
    freq = p.uniform("wave_freq", 1.5, 3.0) if style == "hello" else p.uniform("wave_freq", 0.7, 1.5)
    # the waving starts once the arm is nearly up and stops as it comes down
    osc_env = _envelope(t, start + 0.6 * rise, 0.4 * rise, hold, 0.3 * fall)
    osc = osc_env * np.sin(2 * np.pi * freq * t + p.rng.uniform(0, 2 * np.pi))
    if both:
        same = p.choice("arm_phase", ("mirror", "same")) == "same"
        for k in (0, 1):
            _wave_arm(pose, k, w, env, -osc if (same and k == 1) else osc)
    else:
        k = _LEFT_RIGHT.index(p.choice("side", _LEFT_RIGHT))
        _wave_arm(pose, k, w, env, osc)
        # lean a little away from the raised arm
        pose.spine[:, 1, 1] += env * (-1.0 if k == 0 else 1.0) * p.rad("lean_away_deg", 0, 5)
    add_style_noise(pose, p.rng, t, 0.7)
    return Performance(pose, pelvis, stances)


def plan_wave_one_arm(body: Body, t: np.ndarray, p: Params) -> Performance:
    """Standing, one arm (``side``) raised and waving ("hello" from the elbow or "overhead")."""
    return _wave(body, t, p, both=False)


def plan_wave_both_arms(body: Body, t: np.ndarray, p: Params) -> Performance:
    """Standing, both arms raised and waving, mirrored or swaying to the same side."""
    return _wave(body, t, p, both=True)


def plan_idle(body: Body, t: np.ndarray, p: Params) -> Performance:
    """Standing still: weight shifts, trunk and head sway, arms hanging."""
    pose, pelvis, stances, _ = _stand(body, t, p, sway_scale=1.3)
    add_style_noise(pose, p.rng, t, 1.0)
    return Performance(pose, pelvis, stances)


def plan_reach(body: Body, t: np.ndarray, p: Params) -> Performance:
    """Both arms brought forward and together, towards the camera, one or more times.

    The hands travel along the line of sight (the paper's foreshortening clip): elbows bent
    first, then the arms extend forward with the hands meeting in front of the chest.
    """
    pose, pelvis0, stances, heading = _stand(body, t, p, sway_scale=0.6)
    u, r = p.uniform, p.rad
    duration = float(t[-1]) if len(t) else 0.0
    arm = body.upper_arm + body.forearm + body.hand
    gap = u("hand_gap", 0.0, 0.15)
    adduct = np.arcsin(np.clip((body.shoulder_half_width - 0.5 * gap) / arm, 0.0, 0.9))
    flex_top, elbow_top = r("reach_flex_deg", 70, 100), r("reach_elbow_deg", 4, 20)
    lean, push = r("reach_lean_deg", 3, 15), u("reach_shift", 0.0, 0.06)
    wrist = r("reach_wrist_deg", -50, 10)
    env = np.zeros(len(t))
    start = u("reach_start", -0.6, 0.8)
    reps = 0
    while start < duration + 1.0 and reps < 8:  # keep reaching until the clip ends
        rise, hold = u(f"rise_time_{reps}", 0.4, 0.8), u(f"hold_time_{reps}", 0.3, 1.5)
        fall, rest = u(f"lower_time_{reps}", 0.4, 0.8), u(f"rest_time_{reps}", 0.2, 1.0)
        env = np.maximum(env, _envelope(t, start, rise, hold, fall))
        start += rise + hold + fall + rest
        reps += 1
    # elbows lead (bent early in the reach, straight at full reach)
    bend = np.sin(np.pi * np.clip(env, 0, 1)) ** 2
    e = env[:, None]
    target = np.stack([flex_top * env, -adduct * env, np.zeros_like(env)], axis=-1)
    pose.shoulder[:] = (1 - e[:, None]) * pose.shoulder + e[:, None] * target[:, None]
    pose.elbow[:] = ((1 - env) * pose.elbow[:, 0] + env * elbow_top + np.radians(60) * bend)[:, None]
    pose.wrist[:, :, 0] += (env * wrist)[:, None]
    pose.spine[:, 0, 0] += 0.5 * lean * env
    pose.spine[:, 1, 0] += 0.5 * lean * env
    pose.neck[:, 0] -= 0.6 * lean * env

    def pelvis(tt):
        c = pelvis0(tt)
        return c + forward(heading) * (push * np.interp(tt, t, env))[:, None]

    add_style_noise(pose, p.rng, t, 0.6)
    p.values["reaches"] = reps
    return Performance(pose, pelvis, stances)
