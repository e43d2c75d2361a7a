"""What a motion kind plans (:class:`Performance`) and how a plan becomes joint positions.

A planner fills the root and upper-body angles of a :class:`~.body.Pose`, a pelvis trajectory and
a footstep plan per foot; :func:`realize` then evaluates the feet, lowers the pelvis where the legs
could not reach the planted feet, solves the legs by IK and runs forward kinematics.

Example:
    >>> import numpy as np
    >>> p = Params(np.random.default_rng(0), {"speed": 1.2})
    >>> p.uniform("speed", 0.8, 1.6), round(p.uniform("lean_deg", 0, 1), 3)
    (1.2, 0.637)
    >>> p.check_used("walk")  # no style keyword left over
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import MotionPriorError
from .body import Body, Pose, forward_kinematics
from .curves import smooth_noise
from .feet import PelvisFn, Stance, clear_floor, foot_track
from .legs import pelvis_height, solve_legs


class Params:
    """Sampled motion parameters, each overridable by a ``**style`` keyword of the same name.

    Angles are named ``*_deg`` and sampled in degrees; :meth:`rad` converts.
    """

    def __init__(self, rng: np.random.Generator, style: dict):
        self.rng = rng
        self.style = dict(style)
        self.values: dict = {}
        self._used: set[str] = set()

    def _take(self, name: str, draw):
        self._used.add(name)
        value = self.style[name] if name in self.style else draw()
        self.values[name] = value
        return value

    def uniform(self, name: str, lo: float, hi: float) -> float:
        value = self._take(name, lambda: self.rng.uniform(lo, hi))
        if not isinstance(value, (int, float, np.floating, np.integer)) or not np.isfinite(value):
            raise MotionPriorError(f"style parameter {name!r} must be a finite number; got {value!r}")
        self.values[name] = float(value)
        return float(value)

    def choice(self, name: str, options: Sequence):
        value = self._take(name, lambda: options[int(self.rng.integers(len(options)))])
        if value not in options:
            raise MotionPriorError(f"style parameter {name!r} must be one of {list(options)}; "
                                   f"got {value!r}")
        return value

    def rad(self, name: str, lo_deg: float, hi_deg: float) -> float:
        return float(np.radians(self.uniform(name, lo_deg, hi_deg)))

    def check_used(self, kind: str) -> None:
        unknown = sorted(set(self.style) - self._used)
        if unknown:
            raise MotionPriorError(
                f"unknown style parameter(s) {unknown} for {kind!r}; it takes {sorted(self._used)}")


@dataclass
class Performance:
    """A planned motion: upper-body angles, pelvis path and footsteps.

    ``pose.root_pos`` is ignored on input; ``pelvis(t)`` gives the planned pelvis ``(n, 3)`` at
    any times (the feet of a jump are laid out relative to it), before the reach limit.
    """

    pose: Pose
    pelvis: PelvisFn
    stances: tuple[list[Stance], list[Stance]]


def realize(body: Body, t: np.ndarray, perf: Performance, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions ``(T, J, 3)`` float64 metres and foot contacts ``(T, 2)`` (left, right)."""
    tracks = tuple(foot_track(body, t, st, perf.pelvis) for st in perf.stances)
    for tr in tracks:
        clear_floor(body, tr)
    pose = perf.pose
    pose.root_pos = np.array(perf.pelvis(t), np.float64)
    pose.root_pos[:, 1] = pelvis_height(body, pose, tracks, fps)
    solve_legs(body, pose, tracks)
    contacts = np.stack([tr.flat for tr in tracks], axis=1)
    return forward_kinematics(body, pose), contacts


def add_style_noise(pose: Pose, rng: np.random.Generator, t: np.ndarray, scale: float = 1.0) -> None:
    """Add smooth low-frequency wobble (a few degrees) to the root and upper-body angles."""
    deg = np.pi / 180.0 * scale
    pose.root[:, 1:] += smooth_noise(rng, t, 1.5 * deg, (2,))
    pose.spine += smooth_noise(rng, t, 2.0 * deg, (2, 3))
    pose.neck += smooth_noise(rng, t, 5.0 * deg, (3,), freq=(0.1, 0.5))
    pose.shoulder += smooth_noise(rng, t, 4.0 * deg, (2, 3))
    pose.elbow += smooth_noise(rng, t, 5.0 * deg, (2,))
    pose.wrist += smooth_noise(rng, t, 8.0 * deg, (2, 2))
    pose.elbow[:] = soft_floor(pose.elbow, np.radians(3.0))  # elbows never bend backwards


def soft_floor(x: np.ndarray, floor: float, softness: float = np.radians(2.0)) -> np.ndarray:
    """Smooth ``max(x, floor)``: equal to ``x`` well above ``floor``, never below it."""
    return floor + softness * np.logaddexp(0.0, (x - floor) / softness)
