"""The "cardboard people" body model: 14 planar patches joined at the joints, 34 parameters.

Parameters (``(..., 34)``; pixels and radians; image angles are measured from "up", ``-v``,
turning toward ``+u``, so a segment of angle ``a`` and length ``l`` points along
``l * (sin a, -cos a)``):

===========  ==========================================================================
index        meaning
===========  ==========================================================================
0, 1         pelvis ``(u, v)``
2, 3         torso angle and length (pelvis to neck)
4, 5         head angle and length (neck to head)
6, 7         left, right shoulder: lateral offset from the neck across the torso
8, 9         left, right hip: lateral offset from the pelvis across the torso
10 .. 33     angle and length of each limb segment, in :data:`LIMB_SEGMENTS` order:
             left upper arm, forearm, hand; right arm; left thigh, shin, foot; right leg
===========  ==========================================================================

Every segment is a patch (a rectangle in the image, its own appearance in part-local
coordinates): the 12 limb segments, the torso (pelvis to neck, as wide as the shoulders or
hips in the first frame) and the head. Lengths are free, so a limb that turns toward the camera shortens
(foreshortening). Constants per person (patch widths, the drop of the shoulders below the neck,
where the chest sits) come from the initial pose.

Shapes: ``(..., 34)`` parameters, ``(..., J, 2)`` points with ``J = 20``, ``(..., Q, ...)`` per
part with ``Q = 14`` in :data:`~motionprior.body_parts.PART_NAMES` order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch

from ..body_parts import NUM_PARTS, PART_JOINTS, PART_NAMES
from ..errors import MotionPriorError
from ..skeleton import JOINT_INDEX, NUM_JOINTS

NUM_PARAMS = 34
#: The 12 limb segments in parameter order: (part, start joint, end joint).
LIMB_SEGMENTS: tuple[tuple[str, str, str], ...] = tuple(
    (f"{s}_{part}", f"{s}_{a}", f"{s}_{b}")
    for s, limb in (("l", "arm"), ("r", "arm"), ("l", "leg"), ("r", "leg"))
    for part, a, b in (
        (("upper_arm", "shoulder", "elbow"), ("forearm", "elbow", "wrist"), ("hand", "wrist", "hand"))
        if limb == "arm" else
        (("thigh", "hip", "knee"), ("shin", "knee", "ankle"), ("foot", "ankle", "toe"))
    )
)
#: Patch width of every part relative to the torso length (typical adult proportions).
WIDTH_RATIO = {"head": 0.42, "upper_arm": 0.22, "forearm": 0.18, "hand": 0.17, "thigh": 0.3,
               "shin": 0.22, "foot": 0.16}
#: Narrowest torso patch, relative to the torso length (a torso seen from the side).
MIN_TORSO_WIDTH = 0.38
#: Patches reach this far beyond their end joint, relative to their length (head, hands, feet).
END_EXTENSION = {"head": 0.35, "hand": 0.3, "foot": 0.15}


#: ``v @ _TURN`` turns ``(..., 2)`` vectors by +90 degrees in the image: ``(x, y) -> (-y, x)``.
_TURN = torch.tensor([[0.0, 1.0], [-1.0, 0.0]])


def _direction(angle: torch.Tensor) -> torch.Tensor:
    return torch.stack([torch.sin(angle), -torch.cos(angle)], -1)


def _angle(vec: torch.Tensor) -> torch.Tensor:
    return torch.atan2(vec[..., 0], -vec[..., 1])


@dataclass(frozen=True)
class BodyConstants:
    """Per-person constants of the patch model, from the initial pose.

    Attributes:
        widths: ``(Q,)`` patch widths, pixels.
        shoulder_drop: ``(2,)`` left, right shoulders below the neck along the torso, as a
            fraction of the torso length.
        hip_rise: ``(2,)`` left, right hips above the pelvis, same units.
        chest_fraction: where the chest sits from the pelvis (0) to the neck (1).
        lengths: ``(34,)`` initial parameters' lengths (0 where a parameter is not a length),
            pixels: the upper bound of foreshortened lengths.
        chain: ``(J, 18)`` :func:`chain_matrix`.
    """

    widths: torch.Tensor
    shoulder_drop: torch.Tensor
    hip_rise: torch.Tensor
    chest_fraction: float
    lengths: torch.Tensor
    chain: torch.Tensor
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def length_bounds(self, slack: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(index, low, high)``: the length parameters and their bounds, 0.1 and ``slack``
        times the initial lengths (kept per ``slack``: the fit evaluates them thousands of times)."""
        key = float(slack)
        if key not in self._cache:
            idx = (self.lengths > 0).nonzero().flatten()
            self._cache[key] = (idx, 0.1 * self.lengths[idx], key * self.lengths[idx])
        return self._cache[key]


#: Parameters holding the angle, and the length, of the 14 segments the chain is built from:
#: torso, head, then the limbs in :data:`LIMB_SEGMENTS` order.
ANGLES = [2, 4] + [10 + 2 * k for k in range(len(LIMB_SEGMENTS))]
LENGTHS = [a + 1 for a in ANGLES]
#: Start and end joint of every part (the segment it spans), in PART_NAMES order.
PART_START = [JOINT_INDEX[PART_JOINTS[p][0]] for p in PART_NAMES]
PART_END = [JOINT_INDEX[PART_JOINTS[p][1]] for p in PART_NAMES]
_EXTENSION = [END_EXTENSION.get(p.split("_", 1)[-1], 0.0) for p in PART_NAMES]
# the same as index tensors: the fit builds the body thousands of times per video, and a list
# index is converted anew on every use
_ANGLES_T, _LENGTHS_T = torch.tensor(ANGLES), torch.tensor(LENGTHS)
_START_T, _END_T = torch.tensor(PART_START), torch.tensor(PART_END)
_EXTENSION_T = torch.tensor(_EXTENSION)


def chain_matrix(shoulder_drop, hip_rise, chest_fraction: float, dtype=torch.float32) -> torch.Tensor:
    """``(J, 18)``: every body point minus the pelvis as a sum of the 18 chain vectors (the 14
    segments of :data:`ANGLES`, then the lateral offsets of the shoulders and hips)."""
    C = torch.zeros(NUM_JOINTS, 18, dtype=dtype)
    J = JOINT_INDEX
    C[J["chest"], 0] = chest_fraction
    C[J["neck"], 0] = 1.0
    C[J["head"], [0, 1]] = 1.0
    for i, side in enumerate("lr"):
        C[J[f"{side}_shoulder"], 0] = 1.0 - float(shoulder_drop[i])
        C[J[f"{side}_shoulder"], 14 + i] = 1.0
        C[J[f"{side}_hip"], 0] = float(hip_rise[i])
        C[J[f"{side}_hip"], 16 + i] = 1.0
    for k, (_, a, b) in enumerate(LIMB_SEGMENTS):
        C[J[b]] = C[J[a]]
        C[J[b], 2 + k] = 1.0
    return C


def body_points(params: torch.Tensor, const: BodyConstants) -> torch.Tensor:
    """The 20 body points of parameters ``(..., 34)``: ``(..., J, 2)`` pixels.

    Example:
        >>> import torch
        >>> from motionprior.tracker.body import body_points, constants_from_points, fit_parameters
        >>> from motionprior.tracker.init import TEMPLATE_POSE
        >>> pose = torch.as_tensor(TEMPLATE_POSE * 200 + 100)     # a standing person, 200 px tall
        >>> const = constants_from_points(pose)
        >>> params = fit_parameters(pose, const)
        >>> body_points(params, const).shape
        torch.Size([20, 2])
    """
    ang = params[..., _ANGLES_T]
    seg = params[..., _LENGTHS_T, None] * _direction(ang)                                        # (..., 14, 2)
    up = seg[..., 0, :] / params[..., 3:4]
    right = up @ _TURN.to(up)
    lateral = params[..., 6:10, None] * right[..., None, :]                                    # (..., 4, 2)
    V = torch.cat([seg, lateral], -2)
    return params[..., None, 0:2] + const.chain.to(params) @ V


def part_segments(params: torch.Tensor, const: BodyConstants, points: torch.Tensor | None = None):
    """Every patch as a segment with a width (``points``: :func:`body_points` of ``params``,
    when the caller has them already).

    Returns:
        ``(start (..., Q, 2), end (..., Q, 2), width (..., Q))`` pixels: the patch is the
        rectangle of that width centred on the segment from ``start`` to ``end``.
    """
    pts = body_points(params, const) if points is None else points
    a, b = pts[..., _START_T, :], pts[..., _END_T, :]
    ext = _EXTENSION_T.to(params)  # no copy for float32 on the CPU
    b = b + ext[:, None] * (b - a)
    w = const.widths.to(params).expand(*params.shape[:-1], NUM_PARTS)
    return a, b, w


def part_affines(params: torch.Tensor, const: BodyConstants, size: tuple[int, int],
                 points: torch.Tensor | None = None) -> torch.Tensor:
    """Maps from template pixels to image pixels: ``(..., Q, 2, 3)``.

    A part's template is ``size = (h, w)`` pixels: column ``i`` runs along the segment (0 at
    its start, ``w - 1`` at its end), row ``k`` across it (0 on its left edge seen walking from
    start to end... ``h - 1`` on the other).
    """
    h, w = size
    a, b, width = part_segments(params, const, points)
    along = (b - a) / max(w - 1, 1)
    d = b - a
    n = (d @ _TURN.to(d)) / d.norm(dim=-1, keepdim=True).clamp_min(1e-6)
    across = n * (width / max(h - 1, 1))[..., None]
    origin = a - 0.5 * width[..., None] * n
    return torch.stack([along, across, origin], -1)


def part_polygons(params: torch.Tensor, const: BodyConstants) -> torch.Tensor:
    """Corners of every patch, ``(..., Q, 4, 2)`` pixels (for drawing)."""
    A = part_affines(params, const, (2, 2))
    corners = torch.tensor([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]], dtype=A.dtype)
    return torch.einsum("...ij,cj->...ci", A, corners)


def constants_from_points(points: torch.Tensor) -> BodyConstants:
    """Body constants of a complete initial pose ``(J, 2)`` pixels."""
    p = {n: points[i] for n, i in JOINT_INDEX.items()}
    d = p["neck"] - p["pelvis"]
    tl = d.norm()
    if not torch.isfinite(tl) or tl < 4:
        raise MotionPriorError(f"the initial pose's torso (pelvis to neck) must be at least 4 px long; got {float(tl):.1f} px")
    up = d / tl
    widths = []
    for name in PART_NAMES:
        kind = name.split("_", 1)[-1]
        widths.append(torch.maximum(MIN_TORSO_WIDTH * tl, 0.9 * torch.maximum(
            (p["l_shoulder"] - p["r_shoulder"]).norm(), (p["l_hip"] - p["r_hip"]).norm()))
            if name == "torso" else WIDTH_RATIO[kind] * tl)
    drop = torch.stack([-((p[f"{s}_shoulder"] - p["neck"]) @ up) / tl for s in "lr"])
    rise = torch.stack([((p[f"{s}_hip"] - p["pelvis"]) @ up) / tl for s in "lr"])
    chest = float(((p["chest"] - p["pelvis"]) @ up) / tl)
    dt = points.dtype
    chain = chain_matrix(drop, rise, chest, dt)
    const = BodyConstants(torch.stack(widths).to(dt), drop.to(dt), rise.to(dt), chest,
                          torch.zeros(NUM_PARAMS, dtype=dt), chain)
    params = fit_parameters(points, const)
    lengths = torch.zeros(NUM_PARAMS, dtype=dt)
    lengths[LENGTHS] = params[LENGTHS]
    return BodyConstants(const.widths, const.shoulder_drop, const.hip_rise, chest, lengths, chain)


def fit_parameters(points: torch.Tensor, const: BodyConstants) -> torch.Tensor:
    """Parameters ``(34,)`` whose points match ``points (J, 2)`` (exactly, except the chest's
    offset across the torso and the shoulders' and hips' offsets along it)."""
    if points.shape != (NUM_JOINTS, 2) or not torch.isfinite(points).all():
        raise MotionPriorError(f"fit_parameters needs a complete (20, 2) pose; got shape {tuple(points.shape)}"
                               f" with {int((~torch.isfinite(points)).any(-1).sum())} missing points")
    p = {n: points[i] for n, i in JOINT_INDEX.items()}
    out = torch.zeros(NUM_PARAMS, dtype=points.dtype)
    out[0:2] = p["pelvis"]
    d = p["neck"] - p["pelvis"]
    out[2], out[3] = _angle(d), d.norm()
    up = d / d.norm()
    right = torch.stack([-up[1], up[0]])
    h = p["head"] - p["neck"]
    out[4], out[5] = _angle(h), h.norm()
    for i, s in enumerate("lr"):
        out[6 + i] = (p[f"{s}_shoulder"] - p["neck"]) @ right
        out[8 + i] = (p[f"{s}_hip"] - p["pelvis"]) @ right
    q = body_points(out, const)  # the chains start from the model's shoulders and hips
    starts = {n: q[JOINT_INDEX[n]] for n in JOINT_INDEX}
    for k, (_, a, b) in enumerate(LIMB_SEGMENTS):
        seg = p[b] - (starts[a] if a.endswith(("shoulder", "hip")) else p[a])
        out[10 + 2 * k], out[11 + 2 * k] = _angle(seg), seg.norm().clamp_min(1.0)
    return out


def parameter_scale(const: BodyConstants) -> torch.Tensor:
    """``(34,)`` pixels moved per unit of each parameter (an angle moves its segment's end by
    its length): the optimiser works in these pixel units."""
    s = torch.ones(NUM_PARAMS, dtype=const.lengths.dtype)
    s[ANGLES] = 1.0 / const.lengths[LENGTHS].clamp_min(4.0)
    return s
