"""Writer for Biovision Hierarchy (``.bvh``) files: 20 body points to a rigged skeleton.

:func:`write_bvh` turns a motion of the 20 body points (``(T, J, 3)`` metres, Y up) into a BVH
that Blender, MotionBuilder and :func:`motionprior.load_motion` open. The skeleton has the
motion's mean bone lengths (:func:`rigid_joints`), and the joint rotations are solved from the
positions so that forward kinematics reproduces :func:`rigid_joints` of the input exactly (to
the printed digits: 1e-6 cm and 1e-6 degrees).

Skeleton layout (``JOINT_NAMES`` are the BVH joint names):

* ``pelvis`` is the ROOT (6 channels). Its rotation is the body frame: +Y along the spine
  (pelvis to chest), +X towards the left hip, +Z forward, so the rest pose faces +Z.
* Every other body point is a JOINT (3 rotation channels) whose OFFSET is its bone (parent
  point to it) in the rest pose. A joint's rotation aims its one child bone by a minimal swing
  from the rest direction, in its parent's frame. Its channel order puts the axis nearest that
  bone's rest direction in the middle (``ZYX`` for a bone along Y, ``ZXY`` along X, ``YZX``
  along Z), so only a 180-degree swing meets gimbal lock; the root uses ``ZXY``.
* The pelvis and the neck have several child bones; one rotation cannot aim them all, so the
  hips and the shoulders hang from zero-offset helper joints ``l_hip_bone``, ``r_hip_bone``,
  ``l_shoulder_bone``, ``r_shoulder_bone`` (in Blender they show as the pelvis-to-hip and
  neck-to-shoulder bones). The chest follows the pelvis frame, the head the neck's rotation.
* The leaves (``head``, hands, toes) carry an End Site half their bone's length beyond them.
* The rest pose is the mean pose: each bone's rest direction is its mean direction in its
  parent's frame, so the angles stay small and away from gimbal lock.

Files in centimetres are read back by :func:`motionprior.load_motion` through the built-in rig
``motionprior`` (``motionprior/io/rigs/motionprior.yaml``). Files in other units name their
helper joints ``<point>_bone_<units>`` so auto-detection refuses them instead of misreading
their scale; read them with ``load_motion(path, rig=export_rig(units))``.

Example:
    >>> import numpy as np, tempfile, os
    >>> from motionprior import load_motion
    >>> from motionprior.synth import generate_motion
    >>> m = generate_motion("walk", num_frames=20, rng=np.random.default_rng(0))
    >>> path = os.path.join(tempfile.mkdtemp(), "walk.bvh")
    >>> encoded = write_bvh(path, m.joints, m.fps)
    >>> back = load_motion(path)
    >>> back.meta["rig"], back.joints.shape, bool(np.abs(back.joints - encoded).max() < 1e-4)
    ('motionprior', (20, 20, 3), True)
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np

from ..atomic import atomic_write
from ..errors import MotionPriorError
from ..skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS, PARENTS
from .rig import UNITS, RigMap, load_rig

__all__ = ["export_rig", "rigid_joints", "write_bvh"]

#: Body points whose bones hang from a zero-offset helper joint ``<point>_bone``.
HELPER_POINTS: tuple[str, ...] = ("l_hip", "r_hip", "l_shoulder", "r_shoulder")
#: Units :func:`write_bvh` accepts (those of rig maps).
EXPORT_UNITS: tuple[str, ...] = ("cm", "m", "mm", "inch")

_CHILDREN: tuple[tuple[int, ...], ...] = tuple(
    tuple(c for c, p in enumerate(PARENTS) if p == j) for j in range(NUM_JOINTS)
)
_DECIMALS = 6


# ----------------------------------------------------------------------------------------------
# Validation


def _check_joints(joints, what: str) -> np.ndarray:
    try:
        j = np.asarray(joints, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MotionPriorError(
            f"{what}: joints must be a numeric array (T, {NUM_JOINTS}, 3); {exc}") from None
    if j.ndim != 3 or j.shape[1:] != (NUM_JOINTS, 3) or j.shape[0] < 1:
        raise MotionPriorError(
            f"{what}: joints must have shape (T, {NUM_JOINTS}, 3) with T >= 1; got {tuple(j.shape)}"
        )
    if not np.isfinite(j).all():
        t = int(np.nonzero(~np.isfinite(j).all(axis=(1, 2)))[0][0])
        raise MotionPriorError(f"{what}: joints hold NaN or inf (first at frame {t})")
    return j


def _check_fps(fps, what: str) -> float:
    if isinstance(fps, bool) or not isinstance(fps, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(fps)) or float(fps) <= 0:
        raise MotionPriorError(f"{what}: fps must be a positive finite number; got {fps!r}")
    return float(fps)


def _check_units(units, what: str) -> str:
    if units not in EXPORT_UNITS:
        raise MotionPriorError(f"{what}: units must be one of {list(EXPORT_UNITS)}; got {units!r}")
    return units


# ----------------------------------------------------------------------------------------------
# Geometry


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors of ``v`` ``(..., 3)`` and a mask of those too short to have a direction."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = n[..., 0] > 1e-12
    return np.where(ok[..., None], v / np.where(ok[..., None], n, 1.0), 0.0), ok


def _fill(v: np.ndarray, ok: np.ndarray, default: np.ndarray) -> np.ndarray:
    """Replace the frames of ``v`` ``(T, 3)`` where ``ok`` is False by the last valid one before
    them (the first valid one for a leading gap), or by ``default`` if none is valid."""
    if ok.all():
        return v
    if not ok.any():
        return np.broadcast_to(default, v.shape).copy()
    idx = np.where(ok, np.arange(len(ok)), -1)
    idx = np.maximum.accumulate(idx)  # forward fill
    idx[idx < 0] = np.argmax(ok)  # leading gap: the first valid frame
    return v[idx]


def _bone_directions(j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame unit directions ``(T, J, 3)`` and lengths ``(T, J)`` of each point's bone."""
    dirs = np.zeros_like(j)
    dirs[:, :, 1] = 1.0  # the pelvis has no bone
    lengths = np.zeros(j.shape[:2])
    for c, p in enumerate(PARENTS):
        if p < 0:
            continue
        v = j[:, c] - j[:, p]
        u, ok = _unit(v)
        dirs[:, c] = _fill(u, ok, np.array([0.0, 1.0, 0.0]))
        lengths[:, c] = np.linalg.norm(v, axis=-1)
    return dirs, lengths


def _rebuild(root: np.ndarray, dirs: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    out = np.empty_like(dirs)
    out[:, 0] = root
    for c, p in enumerate(PARENTS):
        if p >= 0:
            out[:, c] = out[:, p] + lengths[c] * dirs[:, c]
    return out


def rigid_joints(joints: np.ndarray) -> np.ndarray:
    """The same motion on a skeleton with constant bone lengths.

    Every bone (parent to child, see :data:`~motionprior.skeleton.PARENTS`) keeps its
    per-frame direction and gets its mean length over time; the points are rebuilt from the
    pelvis outward. This is the motion :func:`write_bvh` encodes. A bone of zero length in
    some frame takes its direction from the last frame before (else the first after) where it
    has one.

    Args:
        joints: ``(T, J, 3)`` positions, ``J = 20``, any length unit (metres in motionprior).

    Returns:
        ``(T, J, 3)`` float64 positions in the same unit, with the same pelvis trajectory.

    Example:
        >>> import numpy as np
        >>> from motionprior.synth import generate_motion
        >>> j = generate_motion("walk", num_frames=10, rng=np.random.default_rng(0)).joints
        >>> noisy = j + np.random.default_rng(1).normal(0, 0.01, j.shape)
        >>> r = rigid_joints(noisy)
        >>> bool(np.linalg.norm(r[:, 1] - r[:, 0], axis=-1).std() < 1e-9)
        True
    """
    j = _check_joints(joints, "rigid_joints")
    dirs, lengths = _bone_directions(j)
    return _rebuild(j[:, 0], dirs, lengths.mean(axis=0))


def _skew(v: np.ndarray) -> np.ndarray:
    k = np.zeros(v.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2] = -v[..., 2], v[..., 1]
    k[..., 1, 0], k[..., 1, 2] = v[..., 2], -v[..., 0]
    k[..., 2, 0], k[..., 2, 1] = -v[..., 1], v[..., 0]
    return k


def _swing(rest: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotations ``(T, 3, 3)`` taking the unit vector ``rest`` ``(3,)`` to each unit row of
    ``target`` ``(T, 3)`` about the axis perpendicular to both (no twist)."""
    cross = np.cross(rest, target)
    sin = np.linalg.norm(cross, axis=-1)
    cos = np.einsum("i,ti->t", rest, target)
    angle = np.arctan2(sin, cos)
    # Opposite vectors: turn about a fixed axis perpendicular to the rest direction.
    helper = np.eye(3)[int(np.argmin(np.abs(rest)))]
    fallback = np.cross(rest, helper)
    fallback /= np.linalg.norm(fallback)
    small = sin < 1e-12
    axis = np.where(small[:, None], fallback, cross / np.where(small, 1.0, sin)[:, None])
    k = _skew(axis)
    return (np.eye(3) + np.sin(angle)[:, None, None] * k
            + (1.0 - np.cos(angle))[:, None, None] * (k @ k))


def _body_frame(dirs: np.ndarray) -> np.ndarray:
    """Pelvis world rotations ``(T, 3, 3)``: columns left (+X), spine (+Y), forward (+Z)."""
    y = dirs[:, JOINT_INDEX["chest"]]
    hips = dirs[:, JOINT_INDEX["l_hip"]] - dirs[:, JOINT_INDEX["r_hip"]]
    x, ok = _unit(hips - np.einsum("ti,ti->t", hips, y)[:, None] * y)
    if not ok.all():  # hip line along the spine: borrow a neighbouring frame's hip line
        hips = _fill(hips, ok, np.array([1.0, 0.0, 0.0]))
        x, ok = _unit(hips - np.einsum("ti,ti->t", hips, y)[:, None] * y)
        if not ok.all():
            alt = np.cross(y, [0.0, 0.0, 1.0])
            near_z = np.linalg.norm(alt, axis=-1) < 1e-6
            alt = np.where(near_z[:, None], np.cross(y, [0.0, 1.0, 0.0]), alt)
            x = np.where(ok[:, None], x, _unit(alt)[0])
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


_AXIS = {"X": 0, "Y": 1, "Z": 2}
_PLANE = {0: (1, 2), 1: (2, 0), 2: (0, 1)}  # rotation about axis a turns plane[0] towards plane[1]
#: Rotation order of a joint whose aimed bone rests mostly along X, Y or Z: that axis sits in
#: the middle, so a twist-free swing reaches gimbal lock only when it turns the bone 180 degrees.
_ORDER_FOR_AXIS = {0: "ZXY", 1: "ZYX", 2: "YZX"}


def _axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    p, q = _PLANE[axis]
    m = np.zeros(angle.shape + (3, 3))
    m[..., axis, axis] = 1.0
    m[..., p, p] = m[..., q, q] = np.cos(angle)
    m[..., q, p] = np.sin(angle)
    m[..., p, q] = -np.sin(angle)
    return m


def _euler(m: np.ndarray, order: str) -> np.ndarray:
    """Angles ``(T, 3)`` in degrees, in ``order``, with ``m = R_1 @ R_2 @ R_3`` ``(T, 3, 3)``
    (the BVH convention), continuous over frames: the Euler branch follows the previous frame
    and every angle is unwrapped."""
    i, j, k = (_AXIS[c] for c in order)
    e = 1.0 if (j - i) % 3 == 1 else -1.0  # +1 for cyclic orders (XYZ, YZX, ZXY)
    cos_b = np.hypot(m[:, i, i], m[:, i, j])
    b = np.arctan2(e * m[:, i, k], cos_b)
    a = np.arctan2(-e * m[:, j, k], m[:, k, k])
    c = np.arctan2(-e * m[:, i, j], m[:, i, i])
    gimbal = cos_b < 1e-9
    if gimbal.any():  # only a combination of the outer angles is defined: put it all in a
        c[gimbal] = 0.0
        rest = m[gimbal] @ np.swapaxes(_axis_rotation(j, b[gimbal]), -1, -2)  # = R_i(a)
        p, q = _PLANE[i]
        a[gimbal] = np.arctan2(rest[:, q, p], rest[:, p, p])
    prim = np.stack([a, b, c], axis=-1)
    alt = np.stack([a + np.pi, np.pi - b, c + np.pi], axis=-1)  # the same rotation

    def dist(u, v):
        d = np.mod(u - v + np.pi, 2 * np.pi) - np.pi
        return (d * d).sum(axis=-1)

    # dist(alt_t, alt_t-1) = dist(prim_t, prim_t-1) and dist(alt_t, prim_t-1) = dist(prim_t,
    # alt_t-1), so the branch switches wherever the other branch is closer to the last frame.
    flip = np.zeros(len(m), bool)
    flip[1:] = dist(alt[1:], prim[:-1]) < dist(prim[1:], prim[:-1])
    use_alt = (np.cumsum(flip) % 2).astype(bool)
    angles = np.where(use_alt[:, None], alt, prim)
    return np.rad2deg(np.unwrap(angles, axis=0))


def _compose(deg: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices ``(T, 3, 3)`` from angles ``(T, 3)`` in degrees, in ``order``."""
    rad = np.deg2rad(deg)
    out = _axis_rotation(_AXIS[order[0]], rad[:, 0])
    for n in (1, 2):
        out = out @ _axis_rotation(_AXIS[order[n]], rad[:, n])
    return out


# ----------------------------------------------------------------------------------------------
# Skeleton and channels


class _Joint:
    def __init__(self, name: str, parent: "_Joint | None", offset: np.ndarray):
        self.name, self.parent, self.offset = name, parent, offset
        self.children: list[_Joint] = []
        self.end_site: np.ndarray | None = None
        self.order = "ZXY"  # rotation channel order
        self.angles: np.ndarray | None = None  # (T, 3) degrees, in ``order``
        self.world: np.ndarray | None = None  # (T, 3, 3)
        if parent is not None:
            parent.children.append(self)


def _solve(rigid: np.ndarray, units: str) -> _Joint:
    """Build the joint tree with offsets (file units) and per-frame angles from rigid points."""
    dirs, lengths = _bone_directions(rigid)
    lengths = lengths.mean(axis=0) / UNITS[units]
    suffix = "_bone" if units == "cm" else f"_bone_{units}"

    def add(point: int, attach: _Joint, rest: np.ndarray | None = None) -> None:
        """Add body point ``point`` below ``attach``; unless already solved (the root),
        ``attach``'s rotation is solved here to aim this point's bone from ``rest``."""
        if attach.world is None:
            parent_world = attach.parent.world
            target = np.einsum("tji,tj->ti", parent_world, dirs[:, point])  # in the parent frame
            mean, ok = _unit(target.mean(axis=0))
            rest = mean if ok else target[0]
            attach.world = parent_world @ _swing(rest, target)
            attach.order = _ORDER_FOR_AXIS[int(np.argmax(np.abs(rest)))]
        joint = _Joint(JOINT_NAMES[point], attach, lengths[point] * rest)
        children = _CHILDREN[point]
        if not children:
            joint.end_site = 0.5 * lengths[point] * rest
        primary = [c for c in children if JOINT_NAMES[c] not in HELPER_POINTS]
        if len(primary) > 1:  # pragma: no cover - not the case for the 20 body points
            raise AssertionError(f"{JOINT_NAMES[point]} needs helper joints for {primary}")
        if primary:
            add(primary[0], joint)
        else:
            joint.world = attach.world  # a leaf: its rotation stays zero
        for child in children:
            if JOINT_NAMES[child] in HELPER_POINTS:
                add(child, _Joint(JOINT_NAMES[child] + suffix, joint, np.zeros(3)))

    root = _Joint("pelvis", None, np.zeros(3))
    root.world = _body_frame(dirs)
    add(JOINT_INDEX["chest"], root, np.array([0.0, 1.0, 0.0]))  # the body frame's +Y
    for child in _CHILDREN[0]:
        if JOINT_NAMES[child] in HELPER_POINTS:
            add(child, _Joint(JOINT_NAMES[child] + suffix, root, np.zeros(3)))

    for j in _walk(root):
        local = j.world if j.parent is None else np.einsum("tji,tjk->tik", j.parent.world, j.world)
        j.angles = _euler(local, j.order)
    return root


def _walk(j: _Joint):
    yield j
    for ch in j.children:
        yield from _walk(ch)


def _fmt(v) -> str:
    rounded = np.round(np.asarray(v, np.float64), _DECIMALS) + 0.0  # no "-0.000000"
    return " ".join(f"{x:.{_DECIMALS}f}" for x in rounded)


def _hierarchy_text(root: _Joint) -> str:
    lines = ["HIERARCHY"]

    def emit(j: _Joint, depth: int) -> None:
        pad = "\t" * depth
        lines.append(f"{pad}{'ROOT' if j.parent is None else 'JOINT'} {j.name}")
        lines.append(pad + "{")
        lines.append(f"{pad}\tOFFSET {_fmt(j.offset)}")
        if j.parent is None:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition "
                         "Zrotation Xrotation Yrotation")
        else:
            lines.append(f"{pad}\tCHANNELS 3 " + " ".join(f"{a}rotation" for a in j.order))
        for ch in j.children:
            emit(ch, depth + 1)
        if j.end_site is not None:
            lines.extend([f"{pad}\tEnd Site", pad + "\t{",
                          f"{pad}\t\tOFFSET {_fmt(j.end_site)}", pad + "\t}"])
        lines.append(pad + "}")

    emit(root, 0)
    return "\n".join(lines) + "\n"


def export_rig(units: str = "cm") -> RigMap:
    """The rig map that reads back a :func:`write_bvh` file written in ``units``.

    For ``"cm"`` this is the built-in rig ``motionprior``, which :func:`motionprior.load_motion`
    detects by itself; for other units pass it explicitly.

    Example:
        >>> export_rig("m").scale, export_rig("m").detect[0]
        (1.0, 'l_hip_bone_m')
    """
    units = _check_units(units, "export_rig")
    base = load_rig("motionprior")
    if units == "cm":
        return base
    return RigMap(name=f"motionprior_{units}", scale=UNITS[units], joints=dict(base.joints),
                  up="y", detect=tuple(f"{p}_bone_{units}" for p in HELPER_POINTS),
                  source=f"motionprior.io.bvh_export.export_rig({units!r})")


def write_bvh(path: str | os.PathLike, joints: np.ndarray, fps: float, *, units: str = "cm"
              ) -> np.ndarray:
    """Write a motion of the 20 body points as a BVH file, atomically.

    The skeleton has the motion's mean bone lengths; rotations are solved so that the file's
    forward kinematics gives :func:`rigid_joints` of ``joints`` (within about 1e-7 m). See the
    module docstring for the skeleton's layout.

    Args:
        path: the ``.bvh`` file to write (its folder is created if needed).
        joints: ``(T, J, 3)`` positions in metres, world Y up, ``J = 20`` in
            :data:`~motionprior.skeleton.JOINT_NAMES` order.
        fps: frames per second; the file's ``Frame Time`` is ``1 / fps``.
        units: length unit of the file: ``"cm"`` (what :func:`motionprior.load_motion`
            detects), ``"m"``, ``"mm"`` or ``"inch"`` (read those with
            ``rig=export_rig(units)``).

    Returns:
        ``(T, J, 3)`` float64 metres: the rigid motion the file encodes.

    Raises:
        MotionPriorError: bad ``joints``, ``fps``, ``units`` or path, or the file cannot be
            written (the message names it); no partial or temporary file is left.

    Example:
        >>> import numpy as np, tempfile, os
        >>> from motionprior.synth import generate_motion
        >>> m = generate_motion("jump", num_frames=30, rng=np.random.default_rng(0))
        >>> out = write_bvh(os.path.join(tempfile.mkdtemp(), "jump.bvh"), m.joints, m.fps)
        >>> out.shape
        (30, 20, 3)
    """
    path = Path(path)
    what = f"write_bvh({path})"
    j = _check_joints(joints, what)
    fps = _check_fps(fps, what)
    units = _check_units(units, what)
    if path.suffix.lower() != ".bvh":
        raise MotionPriorError(f"{path}: a BVH file name must end in .bvh")

    rigid = rigid_joints(j)
    root = _solve(rigid, units)
    scale = 1.0 / UNITS[units]
    nodes = list(_walk(root))
    columns = [rigid[:, 0] * scale] + [n.angles for n in nodes]
    values = np.concatenate(columns, axis=1)
    frame_time = f"{1.0 / fps:.10g}"

    def write(tmp: str) -> None:
        buf = io.StringIO()
        np.savetxt(buf, np.round(values, _DECIMALS) + 0.0, fmt=f"%.{_DECIMALS}f", delimiter=" ")
        with open(tmp, "w", encoding="ascii", newline="\n") as f:
            f.write(_hierarchy_text(root))
            f.write(f"MOTION\nFrames: {values.shape[0]}\nFrame Time: {frame_time}\n")
            f.write(buf.getvalue())

    try:
        atomic_write(path, write, suffix=".tmp.bvh")
    except OSError as exc:
        raise MotionPriorError(f"{path}: cannot write the BVH file: {exc}") from exc
    return rigid
