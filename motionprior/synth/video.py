"""Synthetic single-camera video of a :class:`~motionprior.Motion`, with ground truth.

The body is drawn as the 14 parts of :data:`~motionprior.body_parts.PART_NAMES` with the
orthographic camera of :mod:`motionprior.camera`: limbs are capsules, the torso is the outline of
a box through the shoulders, hips and neck, the head an ellipse around the head point. Parts are
painted far to near (painter's algorithm on the camera ``z`` of each part's centre) over a fixed
textured background. Every part carries its own procedural texture, looked up in part-local
coordinates (``s`` along the part from its start joint, ``t`` across it in ``[-1, 1]``), so the
texture moves with the part and an appearance tracker can follow it.

Pixel convention: pixel ``[v, u]`` of an image has its centre at ``(u, v)`` in the pixel
coordinates of :func:`motionprior.camera.project` (OpenCV's convention).

Example:
    >>> import numpy as np
    >>> from motionprior.synth import generate_motion
    >>> m = generate_motion("walk", num_frames=8, rng=np.random.default_rng(0))
    >>> video = render_video(m, theta=np.pi / 2, image_size=(120, 160))
    >>> video.frames.shape, video.points2d.shape, video.visibility.shape
    ((8, 120, 160, 3), (8, 20, 2), (8, 20))
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass
from numbers import Integral, Real

import cv2
import numpy as np
import torch

from ..body_parts import NUM_PARTS, PART_INDEX, PART_JOINTS, PART_NAMES
from ..camera import project, to_camera, world_to_camera
from ..io.video import write_video  # noqa: F401  (re-exported: synth videos are written with it)
from ..errors import MotionPriorError
from ..motion import Motion
from ..skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS

__all__ = ["PART_JOINTS", "PART_NAMES", "SyntheticVideo", "render_video", "write_video"]

# Proportions, as fractions of the standing height H (floor to the top of the head).
_HEAD_TOP = 0.068  # head point to the top of the skull
_HEAD_HALF_WIDTH = 0.056
_TORSO_HALF_DEPTH = 0.06  # chest/belly half thickness
# shoulders and hips widened about the body's midline: hip joints lie well inside the pelvis,
# shoulder joints near the torso's edge (a hanging arm stays beside the torso)
_SHOULDER_WIDEN, _HIP_WIDEN = 1.05, 1.35
_LIMB_WIDTH = {"upper_arm": 0.055, "forearm": 0.045, "hand": 0.04,
               "thigh": 0.08, "shin": 0.06, "foot": 0.045}

#: Tolerance (metres) of the visibility test against the depth buffer.
VISIBILITY_TOLERANCE = 0.03
_TEX_SHAPE = (32, 16)  # texture rows along s, columns across t

_J = JOINT_INDEX
_PART_ENDS = np.array([[_J[a], _J[b]] for a, b in (PART_JOINTS[p] for p in PART_NAMES)])
_TORSO_JOINTS = ("pelvis", "chest", "neck", "l_shoulder", "r_shoulder", "l_hip", "r_hip")


def _joint_parts() -> tuple[frozenset[int], ...]:
    """The parts each joint lies on (the end points of a part, and the torso's own points)."""
    owners: list[set[int]] = [set() for _ in JOINT_NAMES]
    for p, (a, b) in enumerate(_PART_ENDS):
        owners[a].add(p)
        owners[b].add(p)
    for name in _TORSO_JOINTS:
        owners[_J[name]].add(PART_INDEX["torso"])
    return tuple(frozenset(o) for o in owners)


_JOINT_PARTS = _joint_parts()


@dataclass(frozen=True, eq=False)
class SyntheticVideo:
    """A rendered video and its ground truth.

    Attributes:
        frames: ``(T, H, W, 3)`` uint8 RGB.
        points2d: ``(T, J, 2)`` float32 true pixel positions ``(u, v)`` of the 20 body points,
            exactly :func:`motionprior.camera.project` with this camera.
        visibility: ``(T, J)`` bool; True where no part nearer to the camera covers the point's
            pixel. Points outside the image are False.
        joint_depth: ``(T, J)`` float32 camera ``z`` of each point, metres (larger is farther).
        part_depth: ``(T, P)`` float32 camera ``z`` of each part's centre, metres, ``P = 14`` in
            :data:`PART_NAMES` order.
        part_labels: ``(T, H, W)`` int8 index of the part seen at each pixel, ``-1`` background.
        background: ``(H, W, 3)`` uint8 RGB: the static background before lighting, blur and
            noise.
        theta: yaw of the camera, radians.
        scale: pixels per metre.
        offset: ``(2,)`` float32 image translation ``(v_u, v_v)``, pixels.
        pitch, roll: camera tilt, radians.
        fps: frames per second.
        focal: a pinhole render's focal length, pixels (``None``: orthographic; then
            ``points2d`` is :func:`~motionprior.camera.project`'s, else the perspective
            projection of ``camera_joints`` with the principal point at the image centre).
        camera_joints: a pinhole render's ``(T, J, 3)`` camera-frame joints, metres, absolute
            depth (``None`` for an orthographic render).
        camera_height: a pinhole render's lens above the motion's floor (``y = 0``), metres.
    """

    frames: np.ndarray
    points2d: np.ndarray
    visibility: np.ndarray
    joint_depth: np.ndarray
    part_depth: np.ndarray
    part_labels: np.ndarray
    background: np.ndarray
    theta: float
    scale: float
    offset: np.ndarray
    pitch: float
    roll: float
    fps: float
    focal: float | None = None
    camera_joints: np.ndarray | None = None
    camera_height: float | None = None

    @property
    def num_frames(self) -> int:
        return int(self.frames.shape[0])

    @property
    def image_size(self) -> tuple[int, int]:
        """``(H, W)`` in pixels."""
        return int(self.frames.shape[1]), int(self.frames.shape[2])


def _real(name: str, value, *, minimum: float | None = None, below: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)) \
            or not np.isfinite(float(value)):
        raise MotionPriorError(f"{name} must be a finite number; got {value!r}")
    value = float(value)
    if minimum is not None and value < minimum:
        raise MotionPriorError(f"{name} must be >= {minimum}; got {value}")
    if below is not None and value >= below:
        raise MotionPriorError(f"{name} must be < {below}; got {value}")
    return value


def _check_image_size(image_size) -> tuple[int, int]:
    ok = isinstance(image_size, (tuple, list)) and len(image_size) == 2 and all(
        isinstance(n, Integral) and not isinstance(n, bool) and n >= 16 for n in image_size)
    if not ok:
        raise MotionPriorError(
            f"image_size must be (H, W), two integers of at least 16 pixels; got {image_size!r}")
    return int(image_size[0]), int(image_size[1])


def standing_height(joints: np.ndarray) -> float:
    """Median standing height (floor to the top of the head) of ``joints (T, J, 3)``, metres.

    The head point lies a fixed fraction of the height below the top of the skull; the floor is
    taken as the lowest body point of each frame.
    """
    extent = joints[:, _J["head"], 1] - joints[..., 1].min(axis=1)
    return float(np.median(extent)) / (1.0 - _HEAD_TOP)


def _hsv_to_rgb(h: float, s: float, v: float) -> np.ndarray:
    """``(3,)`` float32 RGB in [0, 255] of a colour in HSV, each in [0, 1]."""
    return 255.0 * np.array(colorsys.hsv_to_rgb(h, s, v), np.float32)


def _smooth_noise(rng: np.random.Generator, shape: tuple[int, int], sigma: float,
                  channels: int = 3) -> np.ndarray:
    """``shape + (channels,)`` float32 Gaussian-smoothed noise of unit std, ``sigma`` pixels."""
    white = rng.standard_normal(shape + (channels,)).astype(np.float32)
    out = cv2.GaussianBlur(white, (0, 0), sigma, borderType=cv2.BORDER_REFLECT)
    out = out.reshape(shape + (channels,))
    return out / max(float(out.std()), 1e-6)


def _make_background(rng: np.random.Generator, size: tuple[int, int]) -> np.ndarray:
    """``(H, W, 3)`` float32 colourful textured background, grey levels in [0, 255]."""
    scale = min(size)
    img = 128.0 + 45.0 * _smooth_noise(rng, size, scale / 10.0)
    img += 22.0 * _smooth_noise(rng, size, scale / 40.0)
    img += 8.0 * _smooth_noise(rng, size, 0.8)
    return np.clip(img, 10.0, 245.0)


def _make_textures(rng: np.random.Generator) -> np.ndarray:
    """``(P, S, T, 3)`` float32 texture per part: its own colour, smooth noise and stripes."""
    rows, cols = _TEX_SHAPE
    s = np.linspace(0.0, 1.0, rows, dtype=np.float32)[:, None, None]
    t = np.linspace(-1.0, 1.0, cols, dtype=np.float32)[None, :, None]
    out = np.empty((NUM_PARTS, rows, cols, 3), np.float32)
    for p, name in enumerate(PART_NAMES):
        # golden-ratio hues keep neighbouring parts, and left/right pairs, apart
        hue = (p * 0.618034 + rng.uniform(-0.03, 0.03)) % 1.0
        base = _hsv_to_rgb(hue, rng.uniform(0.55, 0.8), rng.uniform(0.65, 0.85))
        stripes = 0.22 * np.sin(2 * np.pi * (rng.integers(2, 5) * s + rng.uniform(0, 1)))
        band = 0.15 * np.exp(-((t - rng.uniform(-0.6, 0.6)) / 0.25) ** 2)  # breaks the t symmetry
        noise = 0.12 * _smooth_noise(rng, (rows, cols), 2.0) + 0.04 * _smooth_noise(rng, (rows, cols), 0.5)
        out[p] = base * (1.0 + stripes + band + noise)
    return np.clip(out, 0.0, 255.0)


def _lookup(tex: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Bilinear lookup of ``tex (S, T, 3)`` at ``s`` in [0, 1] (rows), ``t`` in [-1, 1] (cols)."""
    rows, cols = tex.shape[:2]
    y = np.clip(s, 0.0, 1.0) * (rows - 1)
    x = (np.clip(t, -1.0, 1.0) + 1.0) * (0.5 * (cols - 1))
    y0 = np.minimum(y.astype(np.int32), rows - 2)
    x0 = np.minimum(x.astype(np.int32), cols - 2)
    fy = (y - y0)[:, None]
    fx = (x - x0)[:, None]
    top = tex[y0, x0] * (1 - fx) + tex[y0, x0 + 1] * fx
    bottom = tex[y0 + 1, x0] * (1 - fx) + tex[y0 + 1, x0 + 1] * fx
    return top * (1 - fy) + bottom * fy


def _box(lo: np.ndarray, hi: np.ndarray, size: tuple[int, int]):
    """Integer pixel ranges covering ``[lo, hi]`` inside the image, or None when empty."""
    u0, v0 = max(int(np.floor(lo[0])), 0), max(int(np.floor(lo[1])), 0)
    u1, v1 = min(int(np.ceil(hi[0])) + 1, size[1]), min(int(np.ceil(hi[1])) + 1, size[0])
    if u0 >= u1 or v0 >= v1:
        return None
    return u0, u1, v0, v1


def _grid(box) -> tuple[np.ndarray, np.ndarray]:
    u0, u1, v0, v1 = box
    uu, vv = np.meshgrid(np.arange(u0, u1, dtype=np.float32), np.arange(v0, v1, dtype=np.float32))
    return uu.ravel(), vv.ravel()


def _axis(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit 2D direction from ``a`` to ``b`` (image up when degenerate) and the length."""
    d = b - a
    n = float(np.hypot(d[0], d[1]))
    return (d / n, n) if n > 1e-3 else (np.array([0.0, -1.0], np.float32), 0.0)


# Each shape returns (flat pixel indices into the box, s, t, front depth, core depth, shade)
# for the pixels it covers, or None.

def _capsule(a2, b2, za, zb, radius_px, radius_m, size):
    box = _box(np.minimum(a2, b2) - radius_px, np.maximum(a2, b2) + radius_px, size)
    if box is None:
        return None
    uu, vv = _grid(box)
    d, length = _axis(a2, b2)
    du, dv = uu - a2[0], vv - a2[1]
    along = du * d[0] + dv * d[1]
    across = dv * d[0] - du * d[1]
    s = np.clip(along / length, 0.0, 1.0) if length > 0 else np.zeros_like(along)
    off = along - s * length
    rho2 = (off * off + across * across) / (radius_px * radius_px)
    inside = rho2 <= 1.0
    if not inside.any():
        return None
    s, t, rho2 = s[inside], across[inside] / radius_px, rho2[inside]
    bulge = np.sqrt(1.0 - rho2)
    core = za + s * (zb - za)
    return box, inside, s, t, core - radius_m * bulge, core, 0.55 + 0.45 * bulge


def _ellipse(centre, neck, z, ra_px, rb_px, radius_m, size):
    r = max(ra_px, rb_px)
    box = _box(centre - r, centre + r, size)
    if box is None:
        return None
    uu, vv = _grid(box)
    d, _ = _axis(neck, centre)
    du, dv = uu - centre[0], vv - centre[1]
    a = (du * d[0] + dv * d[1]) / ra_px
    b = (dv * d[0] - du * d[1]) / rb_px
    rho2 = a * a + b * b
    inside = rho2 <= 1.0
    if not inside.any():
        return None
    a, b, rho2 = a[inside], b[inside], rho2[inside]
    bulge = np.sqrt(1.0 - rho2)
    return box, inside, 0.5 * (a + 1.0), b, z - radius_m * bulge, np.full_like(a, z), 0.6 + 0.4 * bulge


def _torso(cam, uv, height, scale, offset, size):
    """The outline of a box through the widened shoulders and hips (and the neck), thickened
    along the body's forward direction, in orthographic projection."""
    sh_l, sh_r, hip_l, hip_r = (cam[_J[n]] for n in ("l_shoulder", "r_shoulder", "l_hip", "r_hip"))
    pelvis, neck = cam[_J["pelvis"]], cam[_J["neck"]]
    lateral = (sh_r - sh_l) + (hip_r - hip_l)
    lateral /= max(np.linalg.norm(lateral), 1e-6)
    up = neck - pelvis
    up /= max(np.linalg.norm(up), 1e-6)
    forward = np.cross(lateral, up)
    forward /= max(np.linalg.norm(forward), 1e-6)
    half_depth = _TORSO_HALF_DEPTH * height

    def widen(p, q, k):  # both points pushed apart about their midpoint
        m = 0.5 * (p + q)
        return m + k * (p - m), m + k * (q - m)

    corners = np.stack([*widen(sh_l, sh_r, _SHOULDER_WIDEN), *widen(hip_l, hip_r, _HIP_WIDEN), neck])
    corners = np.concatenate([corners + half_depth * forward, corners - half_depth * forward])
    pts = (scale * corners[:, :2] + offset).astype(np.float32)  # orthographic, as camera.project
    hull = cv2.convexHull(pts)[:, 0, :].astype(np.float64)
    if len(hull) < 3:
        return None
    box = _box(hull.min(0), hull.max(0), size)
    if box is None:
        return None
    uu, vv = _grid(box)
    edges = np.roll(hull, -1, axis=0) - hull
    cross = edges[:, 0, None] * (vv[None] - hull[:, 1, None]) - edges[:, 1, None] * (uu[None] - hull[:, 0, None])
    orient = np.sign(np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1]))
    inside = np.all(cross * orient >= 0.0, axis=0)
    if not inside.any():
        return None
    a2, b2 = uv[_J["pelvis"]], uv[_J["neck"]]
    d, length = _axis(a2, b2)
    du, dv = uu[inside] - a2[0], vv[inside] - a2[1]
    s = np.clip((du * d[0] + dv * d[1]) / max(length, 1e-3), 0.0, 1.0)
    across = dv * d[0] - du * d[1]
    hull_across = (hull[:, 1] - a2[1]) * d[0] - (hull[:, 0] - a2[0]) * d[1]
    t = across / max(np.abs(hull_across).max(), 1e-3)
    # the box's extent toward the camera at the middle, falling to the outline's edge
    reach = abs(lateral[2]) * 0.5 * _SHOULDER_WIDEN * np.linalg.norm(sh_r - sh_l) + abs(forward[2]) * half_depth
    bulge = np.sqrt(np.clip(1.0 - t * t, 0.0, 1.0))
    core = pelvis[2] + s * (neck[2] - pelvis[2])
    return box, inside, s, t, core - reach * bulge, core, 0.7 + 0.3 * bulge


def _draw_frame(image, depth, core_depth, labels, cam, uv, height, scale, offset, textures, size):
    """Paint the 14 parts of one frame far to near; returns the ``(P,)`` centre depths."""
    z = cam[:, 2]
    centre = np.empty(NUM_PARTS)
    centre[: 2] = z[_J["head"]], np.mean(z[[_J[n] for n in ("l_shoulder", "r_shoulder", "l_hip", "r_hip")]])
    centre[2:] = 0.5 * (z[_PART_ENDS[2:, 0]] + z[_PART_ENDS[2:, 1]])
    for p in np.argsort(-centre, kind="stable"):
        name = PART_NAMES[p]
        if name == "torso":
            drawn = _torso(cam, uv, height, scale, offset, size)
        elif name == "head":
            drawn = _ellipse(uv[_J["head"]], uv[_J["neck"]], z[_J["head"]], _HEAD_TOP * height * scale,
                             _HEAD_HALF_WIDTH * height * scale, _HEAD_HALF_WIDTH * height, size)
        else:
            a, b = _PART_ENDS[p]
            width = _LIMB_WIDTH[name[2:]] * height
            drawn = _capsule(uv[a], uv[b], z[a], z[b], max(0.5 * width * scale, 0.75), 0.5 * width, size)
        if drawn is None:
            continue
        (u0, u1, v0, v1), inside, s, t, front, core, shade = drawn
        colour = _lookup(textures[p], s, t) * shade[:, None]
        rows, cols = np.divmod(np.flatnonzero(inside), u1 - u0)
        rows += v0
        cols += u0
        image[rows, cols] = colour
        depth[rows, cols] = front
        core_depth[rows, cols] = core
        labels[rows, cols] = p
    return centre


def _visibility(points, z, depth, core_depth, labels, size) -> np.ndarray:
    u = np.rint(points[:, 0]).astype(np.int64)
    v = np.rint(points[:, 1]).astype(np.int64)
    visible = np.zeros(NUM_JOINTS, bool)
    for j in range(NUM_JOINTS):
        if not (0 <= u[j] < size[1] and 0 <= v[j] < size[0]):
            continue
        top = labels[v[j], u[j]]
        if top < 0:
            visible[j] = True
        else:
            # on one of its own parts, compare with the part's axis rather than its near surface
            buffer = core_depth if top in _JOINT_PARTS[j] else depth
            visible[j] = buffer[v[j], u[j]] >= z[j] - VISIBILITY_TOLERANCE
    return visible


def render_video(motion: Motion, *, theta: float = 0.0, scale: float | None = None,
                 offset=None, image_size: tuple[int, int] = (240, 320),
                 body_height_px: float | None = None, pitch: float = 0.0, roll: float = 0.0,
                 lighting: float = 0.0, noise: float = 0.0, blur: float = 0.0,
                 seed: int = 0, focal: float | None = None) -> SyntheticVideo:
    """Render ``motion`` as a textured figure over a textured background, with ground truth.

    Args:
        motion: the motion, ``joints (T, J, 3)`` metres, Y up.
        theta: camera yaw about the vertical axis, radians (0: a body facing +Z faces the camera).
        scale: pixels per metre; by default such that the median standing height of the body is
            ``body_height_px`` pixels. Give ``scale`` or ``body_height_px``, not both.
        offset: ``(2,)`` image translation ``(v_u, v_v)``, pixels; by default the pelvis is
            centred horizontally on average over time, and the body (head top to lowest point)
            vertically.
        image_size: ``(H, W)``, pixels.
        body_height_px: body height in the image, pixels; default ``0.75 * H``.
        pitch, roll: known camera tilt, radians (see :func:`motionprior.camera.tilt_matrix`).
        lighting: relative amplitude, in ``[0, 1)``, of a slow global gain change
            ``1 + lighting * sin(2 pi t / 3 s)``.
        noise: standard deviation of Gaussian pixel noise, grey levels.
        blur: sigma of a Gaussian blur, pixels (0: none).
        seed: seeds the background, the part textures and the noise.
        focal: a pinhole camera's focal length, pixels (principal point at the image centre):
            the points are projected in perspective, from the distance at which the body's
            median standing height is ``body_height_px`` (the parts are drawn at each frame's
            scale at the pelvis). ``None``: the orthographic render above (``scale``, ``offset``).

    Returns:
        A :class:`SyntheticVideo`: ``frames (T, H, W, 3)`` uint8 RGB, ``points2d (T, J, 2)``
        pixels, ``visibility (T, J)`` and the camera used.

    Example:
        >>> import numpy as np
        >>> from motionprior.synth import generate_motion
        >>> m = generate_motion("idle", num_frames=5, rng=np.random.default_rng(1), heading_deg=0.0)
        >>> v = render_video(m, image_size=(120, 160), seed=3)
        >>> v.frames.dtype, v.frames.shape, bool(v.visibility.mean() > 0.8)
        (dtype('uint8'), (5, 120, 160, 3), True)
    """
    if not isinstance(motion, Motion):
        raise MotionPriorError(f"render_video expects a motionprior.Motion; got {type(motion).__name__}")
    size = _check_image_size(image_size)
    theta = _real("theta", theta)
    pitch, roll = _real("pitch", pitch), _real("roll", roll)
    lighting = _real("lighting", lighting, minimum=0.0, below=1.0)
    noise = _real("noise", noise, minimum=0.0)
    blur = _real("blur", blur, minimum=0.0)
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise MotionPriorError(f"seed must be a non-negative integer; got {seed!r}")
    if scale is not None and body_height_px is not None:
        raise MotionPriorError("give scale or body_height_px, not both")
    if scale is not None:
        scale = _real("scale", scale)
        if scale <= 0:
            raise MotionPriorError(f"scale must be positive (pixels per metre); got {scale}")
    if body_height_px is not None:
        body_height_px = _real("body_height_px", body_height_px)
        if body_height_px <= 0:
            raise MotionPriorError(f"body_height_px must be positive; got {body_height_px}")
    if offset is not None:
        offset = np.asarray(offset, dtype=np.float64)
        if offset.shape != (2,) or not np.isfinite(offset).all():
            raise MotionPriorError(f"offset must be two finite pixel values (v_u, v_v); got {offset!r}")

    joints = motion.joints
    height = standing_height(joints)
    if not height > 0:
        raise MotionPriorError(f"the motion has no vertical extent (standing height {height} m)")
    if focal is not None:
        focal = _real("focal", focal)
        if focal <= 0 or scale is not None or offset is not None:
            raise MotionPriorError(f"focal must be a positive number of pixels, without scale or offset; got {focal}")
        return _render_pinhole(motion, theta, pitch, roll, focal, size, body_height_px, lighting, noise, blur, seed,
                               height)
    if scale is None:
        scale = (0.75 * size[0] if body_height_px is None else body_height_px) / height
    th = torch.tensor(theta, dtype=torch.float32)
    sc = torch.tensor(scale, dtype=torch.float32)
    X = torch.from_numpy(joints)
    if offset is None:
        uv0 = project(X, th, sc, torch.zeros(2), pitch, roll).numpy()
        u_c = uv0[:, _J["pelvis"], 0].mean()
        top = uv0[..., 1].min(axis=1) - _HEAD_TOP * height * scale
        v_c = (0.5 * (top + uv0[..., 1].max(axis=1))).mean()
        offset = np.array([0.5 * size[1] - u_c, 0.5 * size[0] - v_c])
    offset = offset.astype(np.float32)
    points2d = project(X, th, sc, torch.from_numpy(offset), pitch, roll).numpy().astype(np.float32)
    cam = to_camera(X, th, pitch, roll).numpy().astype(np.float64)

    uv64 = points2d.astype(np.float64)
    offset64 = offset.astype(np.float64)
    frames, visibility, part_depth, labels_all, background = _draw_video(
        motion, cam, uv64, height, np.full(motion.num_frames, float(scale)), np.tile(offset64, (motion.num_frames, 1)),
        size, lighting, noise, blur, seed)
    return SyntheticVideo(
        frames=frames, points2d=points2d, visibility=visibility,
        joint_depth=cam[..., 2].astype(np.float32), part_depth=part_depth, part_labels=labels_all,
        background=background, theta=theta, scale=float(scale), offset=offset, pitch=pitch, roll=roll,
        fps=motion.fps,
    )


def _draw_video(motion, cam, uv64, height, scales, offsets, size, lighting, noise, blur, seed):
    """Draw every frame: ``cam (T, J, 3)`` camera-frame metres, ``uv64 (T, J, 2)`` pixels, per-frame
    ``scales (T,)`` pixels per metre and ``offsets (T, 2)`` of the parts' drawing."""
    bg_rng, tex_rng, noise_rng = np.random.default_rng(seed).spawn(3)
    background = _make_background(bg_rng, size)
    textures = _make_textures(tex_rng)
    T = motion.num_frames
    frames = np.empty((T,) + size + (3,), np.uint8)
    labels_all = np.empty((T,) + size, np.int8)
    visibility = np.empty((T, NUM_JOINTS), bool)
    part_depth = np.empty((T, NUM_PARTS), np.float32)
    gain = 1.0 + lighting * np.sin(2.0 * np.pi * np.arange(T) / (3.0 * motion.fps))
    for f in range(T):
        image = background.copy()
        depth = np.full(size, np.inf, np.float32)
        core = np.full(size, np.inf, np.float32)
        labels = labels_all[f]
        labels.fill(-1)
        part_depth[f] = _draw_frame(image, depth, core, labels, cam[f], uv64[f], height, float(scales[f]),
                                    offsets[f], textures, size)
        visibility[f] = _visibility(uv64[f], cam[f, :, 2], depth, core, labels, size)
        if lighting:
            image *= gain[f]
        if blur > 0:
            image = cv2.GaussianBlur(image, (0, 0), blur)
        if noise > 0:
            image += noise * noise_rng.standard_normal(image.shape, dtype=np.float32)
        frames[f] = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    return frames, visibility, part_depth, labels_all, np.clip(np.rint(background), 0, 255).astype(np.uint8)


def _render_pinhole(motion, theta, pitch, roll, focal, size, body_height_px, lighting, noise, blur, seed, height):
    """:func:`render_video` through a pinhole camera (its ``focal`` argument)."""
    from ..camera.pinhole import perspective_project

    H, W = size
    target = 0.75 * H if body_height_px is None else float(body_height_px)
    X = torch.from_numpy(motion.joints).to(torch.float64)
    rel = to_camera(X - X[:, _J["pelvis"]].mean(0), torch.tensor(theta, dtype=torch.float64), pitch, roll)
    distance = focal * height / target
    top = rel[..., 1].amin(1) - _HEAD_TOP * height
    mid = 0.5 * (top + rel[..., 1].amax(1)).mean()
    shift = torch.tensor([-float(rel[:, _J["pelvis"], 0].mean()), -float(mid), distance], dtype=torch.float64)
    for _ in range(3):  # centre the whole clip's image horizontally (a walk's near end is larger)
        uv = perspective_project(rel + shift, focal, (W / 2.0, H / 2.0))
        du = 0.5 * float(uv[..., 0].amin() + uv[..., 0].amax()) - W / 2.0
        shift[0] -= du * distance / focal
    cam = (rel + shift).numpy()
    R = world_to_camera(torch.tensor(theta, dtype=torch.float64), pitch, roll)
    lens_height = float(X[:, _J["pelvis"]].mean(0)[1] - (R.T @ shift)[1])
    center = (W / 2.0, H / 2.0)
    uv = perspective_project(torch.from_numpy(cam), focal, center).numpy()
    # the parts are drawn at each frame's scale at the pelvis (their width is a few pixels)
    scales = focal / cam[:, _J["pelvis"], 2]
    offsets = np.tile(np.array(center), (motion.num_frames, 1))
    frames, visibility, part_depth, labels_all, background = _draw_video(
        motion, cam, uv, height, scales, offsets, size, lighting, noise, blur, seed)
    return SyntheticVideo(
        frames=frames, points2d=uv.astype(np.float32), visibility=visibility,
        joint_depth=cam[..., 2].astype(np.float32), part_depth=part_depth, part_labels=labels_all,
        background=background, theta=theta, scale=float(np.median(scales)), offset=np.array(center, np.float32),
        pitch=pitch, roll=roll, fps=motion.fps, focal=float(focal), camera_joints=cam.astype(np.float32),
        camera_height=lens_height)
