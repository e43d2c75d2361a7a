"""Procedural human motions of the 20 body points: the built-in default data.

Each kind is planned as joint angles of a kinematic :class:`~.body.Body` plus a footstep plan and
realised by forward kinematics, so bone lengths are constant by construction.

Foot planting: every foot follows a footstep plan (:mod:`.feet`): heel strike (a pivot about the
heel), foot flat, heel rise (a pivot about the toe), and a C1 Hermite swing to the next step. While
flat the ankle target is exactly fixed and the toe lies on the floor. The pelvis follows its own
smooth planned path; its height is then capped (a soft minimum) by the height from which the legs
can reach the grounded feet, and an analytic two-bone IK places thigh and shin exactly on the
targets (:mod:`.legs`). Planted feet therefore do not slide at all, and no foot point goes below
``y = 0``.

Kinds: ``walk``, ``run`` (with flight phases), ``turn`` (turning on the spot or walking a tight
curve), ``idle`` (standing with sway), ``wave_one_arm``, ``wave_both_arms``,
``reach_toward_camera`` (both arms brought forward and together), ``jump`` (in place or forward,
with a ballistic flight phase). Every parameter is sampled at random within human ranges and can
be fixed by a ``**style`` keyword of the same name (see ``Motion.meta["params"]`` for the names);
``heading_deg = 0`` faces +Z.

Example:
    >>> import numpy as np
    >>> m = generate_motion("walk", num_frames=60, rng=np.random.default_rng(0), heading_deg=0.0)
    >>> m.joints.shape, m.source, m.meta["contacts"].shape
    ((60, 20, 3), 'synthetic:walk', (60, 2))
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable, Sequence

import numpy as np

from ..errors import MotionPriorError
from ..motion import Motion
from .body import Body, random_body
from .gait import plan_gait
from .jump import plan_jump
from .plan import Params, Performance, realize
from .standing import plan_idle, plan_reach, plan_wave_both_arms, plan_wave_one_arm
from .turn import plan_turn

Planner = Callable[[Body, np.ndarray, Params], Performance]

_PLANNERS: dict[str, Planner] = {
    "walk": lambda body, t, p: plan_gait(body, t, p, "walk"),
    "run": lambda body, t, p: plan_gait(body, t, p, "run"),
    "turn": plan_turn,
    "wave_one_arm": plan_wave_one_arm,
    "wave_both_arms": plan_wave_both_arms,
    "reach_toward_camera": plan_reach,
    "jump": plan_jump,
    "idle": plan_idle,
}

#: Names of the motion kinds :func:`generate_motion` knows.
MOTION_KINDS: tuple[str, ...] = tuple(_PLANNERS)


def generate_motion(kind: str, *, num_frames: int = 150, fps: float = 30.0,
                    rng: np.random.Generator, body: Body | None = None, **style) -> Motion:
    """Generate one motion of ``kind``.

    Args:
        kind: one of :data:`MOTION_KINDS`.
        num_frames: frames ``T`` to generate.
        fps: frames per second.
        rng: the only source of randomness.
        body: the performer; a :func:`random_body` when ``None``.
        **style: fixed values for sampled parameters, e.g. ``speed=1.3`` (m/s) or
            ``heading_deg=90``.

    Returns:
        A :class:`~motionprior.motion.Motion` with ``joints`` ``(T, J, 3)`` float32 metres,
        ``subject = body.subject``, ``source = "synthetic:<kind>"`` and ``meta`` holding
        ``"kind"``, ``"params"`` (the sampled parameters), ``"body"`` (the proportions) and
        ``"contacts"``, a ``(T, 2)`` bool array, True where the left / right foot is planted.
    """
    if kind not in _PLANNERS:
        raise MotionPriorError(f"unknown motion kind {kind!r}; choose one of {list(MOTION_KINDS)}")
    if not isinstance(num_frames, (int, np.integer)) or isinstance(num_frames, bool) or num_frames < 1:
        raise MotionPriorError(f"num_frames must be a positive integer; got {num_frames!r}")
    if not isinstance(fps, (int, float)) or not np.isfinite(fps) or fps <= 0:
        raise MotionPriorError(f"fps must be a positive number; got {fps!r}")
    if not isinstance(rng, np.random.Generator):
        raise MotionPriorError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
    if body is None:
        body = random_body(rng)
    t = np.arange(int(num_frames)) / float(fps)
    params = Params(rng, style)
    perf = _PLANNERS[kind](body, t, params)
    params.check_used(kind)
    joints, contacts = realize(body, t, perf, float(fps))
    take = int(rng.integers(1000))
    return Motion(
        joints.astype(np.float32), fps=float(fps), source=f"synthetic:{kind}",
        subject=body.subject, name=f"{kind}_{take:03d}",
        meta={"kind": kind, "params": params.values, "body": body.as_dict(),
              "contacts": contacts},
    )


def generate_dataset(num_subjects: int = 8, motions_per_subject: int = 6, *,
                     num_frames: int = 150, fps: float = 30.0,
                     kinds: Sequence[str] | None = None, seed: int = 0) -> list[Motion]:
    """A deterministic set of motions: ``num_subjects`` bodies, each performing a mix of kinds.

    Kinds are dealt round-robin, so each subject performs ``motions_per_subject`` different
    consecutive kinds and every kind appears about equally often. Subjects are named
    ``"synth_s00"``, ``"synth_s01"``, ...; motions ``"<kind>_<index>"`` over the whole set.

    Example:
        >>> ms = generate_dataset(2, 3, num_frames=30, seed=1)
        >>> [m.name for m in ms][:2], ms[0].subject
        (['walk_000', 'run_001'], 'synth_s00')
    """
    kinds = MOTION_KINDS if kinds is None else ((kinds,) if isinstance(kinds, str) else tuple(kinds))
    for k in kinds:
        if k not in _PLANNERS:
            raise MotionPriorError(f"unknown motion kind {k!r}; choose from {list(MOTION_KINDS)}")
    if not kinds:
        raise MotionPriorError("kinds must name at least one motion kind")
    for name, n in (("num_subjects", num_subjects), ("motions_per_subject", motions_per_subject)):
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 0:
            raise MotionPriorError(f"{name} must be a non-negative integer; got {n!r}")
    root = np.random.default_rng(seed)
    motions: list[Motion] = []
    for s, sub_rng in enumerate(root.spawn(int(num_subjects))):
        body = random_body(sub_rng, subject=f"synth_s{s:02d}")
        for j, rng in enumerate(sub_rng.spawn(int(motions_per_subject))):
            index = s * motions_per_subject + j
            kind = kinds[index % len(kinds)]
            m = generate_motion(kind, num_frames=num_frames, fps=fps, rng=rng, body=body)
            motions.append(replace(m, name=f"{kind}_{index:03d}"))
    return motions
