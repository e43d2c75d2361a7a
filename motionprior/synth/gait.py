"""Walking and running along a (possibly curved) path: footsteps, pelvis and arm swing.

The pelvis centre travels along a path integrated from a speed and a heading that may turn at a
constant rate. Each foot lands every stride ``P`` (the right half a stride after the left) and is
placed where the pelvis will be a fraction ``kappa`` of the way through that ground contact, so the
leg reaches forward at heel strike and trails at toe-off as in human gait. The trunk counter-
rotates against the pelvis, the arms swing opposite to the legs, the head keeps looking ahead.

Example:
    >>> import numpy as np
    >>> from motionprior.synth.body import random_body
    >>> from motionprior.synth.plan import Params, realize
    >>> rng = np.random.default_rng(0)
    >>> body, t = random_body(rng), np.arange(60) / 30.0
    >>> joints, contacts = realize(body, t, plan_gait(body, t, Params(rng, {}), "walk"), 30.0)
    >>> joints.shape, bool(contacts.any())
    ((60, 20, 3), True)
"""

from __future__ import annotations

import numpy as np

from .body import Body, Pose
from .feet import Stance, pivot_shift
from .plan import Params, Performance, add_style_noise

G = 9.81


def forward(theta) -> np.ndarray:
    """``(..., 3)`` facing direction for heading ``theta`` (``0`` faces +Z)."""
    theta = np.asarray(theta, np.float64)
    return np.stack([np.sin(theta), np.zeros_like(theta), np.cos(theta)], axis=-1)


def left(theta) -> np.ndarray:
    """``(..., 3)`` the person's left for heading ``theta`` (``0`` gives +X)."""
    theta = np.asarray(theta, np.float64)
    return np.stack([np.cos(theta), np.zeros_like(theta), -np.sin(theta)], axis=-1)


class Path:
    """A ground path ``c(t)`` integrated from ``speed(t)`` along ``heading(t)`` on a fine grid."""

    def __init__(self, start, heading, speed, t0: float, t1: float, dt: float = 1 / 240):
        self.grid = np.arange(t0, t1 + dt, dt)
        self.heading_grid = heading(self.grid)
        vel = speed(self.grid)[:, None] * forward(self.heading_grid)
        steps = 0.5 * (vel[1:] + vel[:-1]) * dt
        pos = np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])
        i0 = int(np.argmin(np.abs(self.grid)))
        self.pos_grid = pos - pos[i0] + np.asarray(start, np.float64)

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, np.float64)
        return np.stack([np.interp(t, self.grid, self.pos_grid[:, i]) for i in range(3)], axis=-1)

    def heading(self, t) -> np.ndarray:
        return np.interp(t, self.grid, self.heading_grid)


def _sample_gait(body: Body, p: Params, run: bool) -> dict:
    """Draw the gait parameters (names are the ``**style`` keywords)."""
    leg = body.pelvis_height - body.hip_drop
    scale = np.sqrt(leg / 0.92)
    u, r = p.uniform, p.rad
    g: dict = {}
    if run:
        v = g["speed"] = u("speed", 2.2 * scale, 4.2 * scale)
        fast = v / scale - 2.2  # faster runners take quicker, shorter-contact steps
        cadence = u("cadence", 2.55 + 0.1 * fast, 2.95 + 0.1 * fast)  # steps per second
        g["step_length"] = v / cadence
        g["duty"] = u("duty", 0.32 - 0.02 * fast, 0.38 - 0.02 * fast)
        g["land_frac"], g["off_frac"] = u("land_frac", 0.02, 0.04), u("off_frac", 0.13, 0.17)
        g["heel_strike"], g["toe_off"] = r("heel_strike_deg", 0, 12), r("toe_off_deg", 45, 65)
        g["kappa"] = u("kappa", 0.36, 0.42)
        g["width"] = 2 * body.hip_half_width * u("step_width_ratio", 0.15, 0.45)
        kick = v / (3.2 * scale)  # the heel rises higher the faster the run
        g["lift"], g["lift_peak"] = u("lift", 0.10 * kick, 0.24 * kick), u("lift_peak", 0.3, 0.42)
        g["height"] = u("height_factor", 0.89, 0.93)  # at mid-stance, of standing
        g["sway"], g["lean"] = u("sway", 0.004, 0.012), r("lean_deg", 6, 14)
        g["pelvis_yaw"], g["roll"] = r("pelvis_yaw_deg", 4, 9), r("pelvis_roll_deg", 2, 5)
        g["arm_swing"], g["arm_offset"] = r("arm_swing_deg", 25, 45), r("arm_offset_deg", 0, 10)
        g["arm_abd"], g["arm_rot"] = r("arm_abd_deg", 8, 16), r("arm_rot_deg", 10, 25)
        g["elbow"], g["elbow_swing"] = r("elbow_deg", 75, 100), r("elbow_swing_deg", 5, 20)
    else:
        v = g["speed"] = u("speed", 0.85 * scale, 1.65 * scale)
        # step length grows with speed and stature (about 0.41 H at 1.3 m/s)
        g["step_length"] = u("step_scale", 0.93, 1.07) * 0.41 * body.height * (v / 1.3) ** 0.45
        slow = (1.65 - v / scale) / 0.8  # slower walkers spend longer in double support
        g["duty"] = u("duty", 0.60 + 0.04 * slow, 0.62 + 0.04 * slow)
        g["land_frac"], g["off_frac"] = u("land_frac", 0.06, 0.10), u("off_frac", 0.22, 0.28)
        g["heel_strike"], g["toe_off"] = r("heel_strike_deg", 10, 22), r("toe_off_deg", 48, 62)
        g["kappa"] = u("kappa", 0.33, 0.40)
        g["width"] = 2 * body.hip_half_width * u("step_width_ratio", 0.55, 0.85)
        g["lift"], g["lift_peak"] = u("lift", 0.015, 0.045), u("lift_peak", 0.35, 0.5)
        g["height"] = u("height_factor", 0.99, 1.0)
        g["sway"], g["lean"] = u("sway", 0.012, 0.03), r("lean_deg", 2, 7)
        g["pelvis_yaw"], g["roll"] = r("pelvis_yaw_deg", 3, 7), r("pelvis_roll_deg", 2, 5)
        swing = np.sqrt(v / (1.3 * scale))
        g["arm_swing"] = r("arm_swing_deg", 12 * swing, 30 * swing)
        g["arm_offset"] = r("arm_offset_deg", -6, 2)
        g["arm_abd"], g["arm_rot"] = r("arm_abd_deg", 3, 9), r("arm_rot_deg", 0, 15)
        g["elbow"], g["elbow_swing"] = r("elbow_deg", 10, 25), r("elbow_swing_deg", 4, 14)
    g["stride"] = 2 * g["step_length"] / v
    g["toe_out"] = r("toe_out_deg", 3, 12) if not run else r("toe_out_deg", 2, 10)
    g["twist_ratio"] = u("trunk_twist_ratio", 0.4, 1.0)
    g["arm_lag"] = u("arm_lag", 0.0, 0.06)
    g["gaze"] = r("gaze_down_deg", 0, 10)
    g["phase"] = u("gait_phase", 0.0, 1.0)
    return g


def _reach_limits(body: Body, g: dict, run: bool) -> list[tuple[float, float]]:
    """``(time after heel strike, highest pelvis)`` at heel strike, foot flat, heel rise and
    toe-off: the height from which the grounded leg still reaches its ankle (pelvis tilt ignored;
    the reach limit in :mod:`.legs` catches the rest)."""
    P, duty, v = g["stride"], g["duty"], g["speed"]
    travel = v * duty * P  # pelvis travel during one foot's contact
    lateral = abs(0.5 * g["width"] - body.hip_half_width)
    # a runner lands and pushes off on a flexed knee; a walker's knee is nearly straight
    reach = (0.965 if run else 0.995) * body.leg_reach
    hs, to = pivot_shift(body, -g["heel_strike"]), pivot_shift(body, g["toe_off"])
    kappa, a_h = g["kappa"], body.ankle_height
    events = [(0.0, kappa * travel + hs[2], a_h + hs[1]),
              (g["land_frac"] * P, (kappa - g["land_frac"] / duty) * travel, a_h),
              ((duty - g["off_frac"]) * P, (kappa - 1 + g["off_frac"] / duty) * travel, a_h),
              (duty * P, (kappa - 1) * travel + to[2], a_h + to[1])]
    return [(t_ev, ankle_y + body.hip_drop + np.sqrt(max(reach**2 - ahead**2 - lateral**2, 0.0)))
            for t_ev, ahead, ankle_y in events]


def _walk_height(body: Body, g: dict):
    """Pelvis height against time since a left heel strike: an inverted-pendulum sinusoid, peaking
    near mid single-support and lowest just after each heel strike."""
    P = g["stride"]
    mid = (0.5 * g["duty"] - 0.03) * P
    wave = lambda tau: 0.5 * (1 + np.cos(4 * np.pi * (tau - mid) / P))  # noqa: E731
    t_ev, h = np.array(_reach_limits(body, g, False)).T
    c = wave(t_ev)
    # the highest curve (largest top + low) under every limit: a tiny 2-D search
    top0 = g["height"] * body.pelvis_height
    lows = np.linspace(top0 - 0.12, top0, 121)[:, None]
    tops = lows.T
    ok = (lows + c[:, None, None] * (tops - lows) <= h[:, None, None] + 1e-9).all(axis=0)
    ok &= lows <= tops
    i, j = np.unravel_index(np.argmax(np.where(ok, lows + tops, -np.inf)), ok.shape)
    low, top = (float(lows[i, 0]), float(tops[0, j])) if ok.any() else (top0 - 0.12,) * 2
    g["pelvis_low"], g["pelvis_top"] = low, top
    return lambda tau: low + (top - low) * wave(tau)


def _run_height(body: Body, g: dict):
    """Pelvis height against time since a left heel strike: a ballistic parabola in flight and a
    sinusoidal compression in stance, C1 at touch-down and take-off."""
    P, duty = g["stride"], g["duty"]
    stance, flight = duty * P, 0.5 * P - duty * P
    dip = G * flight * stance / (2 * np.pi)  # matches the landing speed of the flight parabola

    def shape(tau):
        tau = np.mod(tau, 0.5 * P)
        return np.where(tau < stance, -dip * np.sin(np.pi * np.minimum(tau, stance) / stance),
                        0.5 * G * (tau - stance) * (0.5 * P - tau))

    contact = min([g["height"] * body.pelvis_height + dip]
                  + [h - float(shape(np.array(t_ev))) for t_ev, h in _reach_limits(body, g, True)])
    g["pelvis_low"], g["pelvis_top"] = contact - dip, contact + G * flight**2 / 8
    return lambda tau: contact + shape(tau)


def _stances(body: Body, g: dict, path: Path, side: float, t_end: float, rng) -> list[Stance]:
    P, duty = g["stride"], g["duty"]
    first = g["phase"] * P + (0.0 if side > 0 else 0.5 * P)
    out = []
    for k in range(int(np.floor(-2.0 - first / P)), int(np.ceil((t_end + 2 * P - first) / P)) + 1):
        t_land = first + k * P
        tau = t_land + g["kappa"] * duty * P
        th = float(path.heading(tau))
        # small per-step scatter: humans never place two steps identically
        jitter = rng.normal(0.0, [0.008, 0.012, np.radians(2.0)])
        pos = (path(np.array([tau]))[0] + left(th) * (side * 0.5 * g["width"] + jitter[0])
               + forward(th) * jitter[1])
        pos[1] = body.ankle_height
        t_off = t_land + duty * P
        out.append(Stance(
            pos=pos, yaw=th + side * g["toe_out"] + jitter[2],
            t_land=t_land, t_flat=t_land + g["land_frac"] * P,
            t_lift=t_off - g["off_frac"] * P, t_off=t_off,
            land_pitch=-g["heel_strike"], off_pitch=g["toe_off"],
            lift=g["lift"], lift_peak=g["lift_peak"],
        ))
    return out


def plan_gait(body: Body, t: np.ndarray, p: Params, kind: str, turn_rate: float | None = None
              ) -> Performance:
    """Plan a ``"walk"`` or ``"run"``; ``turn_rate`` (rad/s) bends the path into a curve."""
    run = kind == "run"
    rng = p.rng
    g = _sample_gait(body, p, run)
    heading0 = p.rad("heading_deg", 0, 360)
    rate = turn_rate if turn_rate is not None else p.rad("curvature_deg", -6, 6)
    start = np.array([p.uniform("start_x", -2, 2), 0.0, p.uniform("start_z", -2, 2)])
    t_end = float(t[-1]) if len(t) else 0.0
    h_noise = rng.uniform(0, 2 * np.pi, 2)
    v = g["speed"]
    P = g["stride"]

    def heading(tt):
        return heading0 + rate * tt + np.radians(3.0) * np.sin(0.4 * tt + h_noise[0])

    def speed(tt):
        return v * (1 + 0.04 * np.sin(0.7 * tt + h_noise[1]))

    path = Path(start, heading, speed, -3 * P - 1.0, t_end + 3 * P + 1.0)
    t_hs = g["phase"] * P  # a left heel strike
    sway = g["sway"]
    height = _run_height(body, g) if run else _walk_height(body, g)
    mid = t_hs + 0.5 * g["duty"] * P  # left mid-stance: the pelvis is over the left foot

    def pelvis(tt):
        tt = np.asarray(tt, np.float64)
        c = path(tt)
        c = c + left(path.heading(tt)) * (sway * np.cos(2 * np.pi * (tt - mid) / P))[:, None]
        c[:, 1] = height(tt - t_hs)
        return c

    pose = Pose.zeros(len(t))
    ph_hs = 2 * np.pi * (t - t_hs) / P
    theta = path.heading(t)
    yaw_off = -g["pelvis_yaw"] * np.cos(ph_hs)
    pose.root[:, 0] = theta + yaw_off
    pose.root[:, 1] = 0.4 * g["lean"] + np.radians(1.5) * np.cos(2 * ph_hs)
    curve_roll = -np.arctan(v * rate / G)
    pose.root[:, 2] = g["roll"] * np.cos(ph_hs - 2 * np.pi * 0.15) + curve_roll
    # the thorax turns against the pelvis and stays upright; the head keeps looking ahead
    twist = -(1 + g["twist_ratio"]) * yaw_off
    pose.spine[:, :, 0] = 0.3 * g["lean"]
    pose.spine[:, 0, 1] = pose.spine[:, 1, 1] = -0.35 * pose.root[:, 2]
    pose.spine[:, 0, 2] = pose.spine[:, 1, 2] = 0.5 * twist
    pose.neck[:, 0] = -0.8 * g["lean"] + g["gaze"]
    pose.neck[:, 2] = -(yaw_off + twist) + 0.25 * rate
    ph_arm = ph_hs - 2 * np.pi * g["arm_lag"]
    for k, side in enumerate((1.0, -1.0)):
        osc = -side * np.cos(ph_arm)  # the left arm is back at left heel strike
        pose.shoulder[:, k, 0] = g["arm_offset"] + g["arm_swing"] * osc
        pose.shoulder[:, k, 1] = g["arm_abd"]
        pose.shoulder[:, k, 2] = g["arm_rot"]
        pose.elbow[:, k] = g["elbow"] + g["elbow_swing"] * 0.5 * (1 + osc)
    add_style_noise(pose, rng, t)
    stances = tuple(_stances(body, g, path, side, t_end, rng) for side in (1.0, -1.0))
    p.values.update({"stride_time": float(P), "step_length_m": float(g["step_length"]),
                     "turn_rate_deg_s": float(np.degrees(rate))})
    return Performance(pose, pelvis, stances)
