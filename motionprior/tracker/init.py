"""The tracker's initial pose: the init file, filling in missing points, and a picture of it.

The init file is JSON, pixels ``(u, v)`` (u right, v down) in the video's own resolution::

    {"frame": 0, "points": {"pelvis": [160.0, 120.0], "l_wrist": [190.5, 118.0]}}

Point names are :data:`~motionprior.skeleton.JOINT_NAMES`; any subset may be given ("l_" is
the person's left, which is on the image's right when they face the camera).
:func:`complete_pose` fills the points left out from body proportions. Keys other than
``frame`` and ``points`` are ignored.

Example:
    >>> import numpy as np
    >>> from motionprior.tracker.init import read_init, complete_pose
    >>> init = read_init({"frame": 0, "points": {"pelvis": [160, 150], "neck": [160, 90]}})
    >>> full = complete_pose(init.points)
    >>> full.shape, bool(np.isfinite(full).all()), full[0].tolist()
    ((20, 2), True, [160.0, 150.0])
"""

from __future__ import annotations

import json
import math
import numbers
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..atomic import atomic_write
from ..errors import MotionPriorError
from ..skeleton import BONES, JOINT_INDEX, JOINT_NAMES, NUM_JOINTS

#: A standing person facing the camera, arms hanging: ``(20, 2)`` ``(u, v)`` in body heights
#: (top of head at ``v = 0``, soles at ``v = 1``; v down), their left at ``+u``. The 2D
#: conventions of :mod:`motionprior.io.keypoints2d`: neck = shoulders' midpoint, pelvis = hips'
#: midpoint, chest half way between, head = ears' midpoint, hand = knuckles, toe = toe tip.
#: Heights from common anthropometric tables (shoulder 0.82, elbow 0.63, wrist 0.48,
#: knuckles 0.43, hip joint 0.53, knee 0.285, ankle 0.04 of stature).
TEMPLATE_POSE: np.ndarray = np.array([
    (0.000, 0.470),   # pelvis
    (0.000, 0.325),   # chest
    (0.000, 0.180),   # neck
    (0.000, 0.080),   # head
    (0.105, 0.180),   # l_shoulder
    (0.125, 0.370),   # l_elbow
    (0.130, 0.520),   # l_wrist
    (0.130, 0.575),   # l_hand
    (-0.105, 0.180),  # r_shoulder
    (-0.125, 0.370),  # r_elbow
    (-0.130, 0.520),  # r_wrist
    (-0.130, 0.575),  # r_hand
    (0.055, 0.470),   # l_hip
    (0.055, 0.715),   # l_knee
    (0.055, 0.960),   # l_ankle
    (0.070, 0.990),   # l_toe
    (-0.055, 0.470),  # r_hip
    (-0.055, 0.715),  # r_knee
    (-0.055, 0.960),  # r_ankle
    (-0.070, 0.990),  # r_toe
])
TEMPLATE_POSE.setflags(write=False)


@dataclass(frozen=True, eq=False)
class InitPose:
    """A parsed init file.

    Attributes:
        frame: the video frame (0-based) the points belong to.
        points: ``(20, 2)`` float64 pixels ``(u, v)``, NaN for points not given. Read-only.
        given: ``(20,)`` bool, which points the file gives. Read-only.
        source: the file's path, or ``"<dict>"`` / ``"<array>"``.
    """

    frame: int
    points: np.ndarray
    given: np.ndarray
    source: str

    def complete(self, allow_mirror: bool = True) -> np.ndarray:
        """All 20 points ``(20, 2)`` pixels: :func:`complete_pose` of :attr:`points`."""
        return complete_pose(self.points, allow_mirror=allow_mirror)

    def to_dict(self) -> dict:
        """The init file's content: ``{"frame": ..., "points": {name: [u, v]}}``."""
        return _init_dict(self.points, self.frame)


def _check_image_size(image_size, where: str) -> tuple[int, int] | None:
    if image_size is None:
        return None
    try:
        h, w = image_size
    except (TypeError, ValueError):
        raise MotionPriorError(f"{where}: image_size must be (height, width) in pixels; got {image_size!r}") from None
    if not all(isinstance(x, (int, np.integer)) and not isinstance(x, bool) and x > 0 for x in (h, w)):
        raise MotionPriorError(f"{where}: image_size must be two positive integers (height, width); got {image_size!r}")
    return int(h), int(w)


def _check_inside(points: np.ndarray, image_size, where: str) -> None:
    size = _check_image_size(image_size, where)
    if size is None:
        return
    h, w = size
    # pixel centres are at integers, so the image spans [-0.5, W - 0.5] x [-0.5, H - 0.5]
    for i, (u, v) in enumerate(points):
        if np.isnan(u):
            continue
        if not (-0.5 <= u <= w - 0.5 and -0.5 <= v <= h - 0.5):
            raise MotionPriorError(
                f"{where}: point '{JOINT_NAMES[i]}' = [{u:g}, {v:g}] is outside the {w} x {h} "
                f"(width x height) frame; expected -0.5 <= u <= {w - 0.5:g} and -0.5 <= v <= {h - 0.5:g}"
            )


def _check_frame(frame, where: str) -> int:
    if not (isinstance(frame, (int, np.integer)) and not isinstance(frame, bool)) or frame < 0:
        raise MotionPriorError(f"{where}: 'frame' must be a non-negative integer (0-based video frame); got {frame!r}")
    return int(frame)


def _make_pose(points: np.ndarray, frame: int, source: str) -> InitPose:
    given = ~np.isnan(points[:, 0])
    points = points.copy()
    points.setflags(write=False)
    given.setflags(write=False)
    return InitPose(frame, points, given, source)


def read_init(path_or_dict: str | os.PathLike | Mapping, image_size: tuple[int, int] | None = None) -> InitPose:
    """Read and validate an init file (format in the module docstring).

    Args:
        path_or_dict: the JSON file, or its already-parsed content.
        image_size: ``(height, width)`` pixels; when given, every point must lie in the frame.

    Returns:
        an :class:`InitPose`; ``points`` ``(20, 2)`` pixels with NaN for points not given.

    Raises:
        MotionPriorError: missing file, bad JSON, negative or non-integer frame, unknown point
            name, a value that is not two finite numbers, or a point outside the frame.

    Example:
        >>> init = read_init({"frame": 3, "points": {"head": [10, 5], "pelvis": [10, 40]}},
        ...                  image_size=(240, 320))
        >>> init.frame, int(init.given.sum()), init.points[3].tolist()
        (3, 2, [10.0, 5.0])
    """
    if isinstance(path_or_dict, Mapping):
        data, where = path_or_dict, "<dict>"
    else:
        path = Path(path_or_dict)
        where = str(path)
        if not path.is_file():
            raise MotionPriorError(f"{where}: init file not found")
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except json.JSONDecodeError as exc:
            raise MotionPriorError(
                f'{where}: not valid JSON ({exc}); expected {{"frame": 0, "points": {{"pelvis": [u, v], ...}}}}'
            ) from exc
        except UnicodeDecodeError as exc:
            raise MotionPriorError(f"{where}: not a UTF-8 JSON text file ({exc})") from exc
    if not isinstance(data, Mapping):
        raise MotionPriorError(f'{where}: expected a JSON object {{"frame": ..., "points": {{...}}}}; got a {type(data).__name__}')
    for key in ("frame", "points"):
        if key not in data:
            raise MotionPriorError(f"{where}: missing key '{key}'; an init file has 'frame' and 'points'")
    frame = _check_frame(data["frame"], where)
    given = data["points"]
    if not isinstance(given, Mapping):
        raise MotionPriorError(f"{where}: 'points' must be an object of name: [u, v]; got a {type(given).__name__}")
    if not given:
        raise MotionPriorError(f"{where}: 'points' is empty; give at least one of {list(JOINT_NAMES)}")
    points = np.full((NUM_JOINTS, 2), np.nan)
    for name, value in given.items():
        if name not in JOINT_INDEX:
            raise MotionPriorError(f"{where}: unknown point name {name!r}; valid names are {list(JOINT_NAMES)}")
        ok = (isinstance(value, (list, tuple, np.ndarray)) and len(value) == 2
              and all(isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) for x in value))
        if not ok:
            raise MotionPriorError(f"{where}: point '{name}' must be [u, v], two numbers in pixels; got {value!r}")
        if not all(math.isfinite(x) for x in value):
            raise MotionPriorError(f"{where}: point '{name}' must be finite; got {value!r}")
        points[JOINT_INDEX[name]] = [float(x) for x in value]
    _check_inside(points, image_size, where)
    return _make_pose(points, frame, where)


def init_from_array(arr, frame: int = 0, image_size: tuple[int, int] | None = None) -> InitPose:
    """An :class:`InitPose` from ``(20, 2)`` pixels, NaN rows for points not given.

    Example:
        >>> import numpy as np
        >>> pts = np.full((20, 2), np.nan); pts[0] = (5, 6)
        >>> init_from_array(pts).given.nonzero()[0].tolist()
        [0]
    """
    where = "<array>"
    points = _check_points(arr, where)
    if not (~np.isnan(points[:, 0])).any():
        raise MotionPriorError(f"{where}: every point is NaN; give at least one")
    frame = _check_frame(frame, where)
    _check_inside(points, image_size, where)
    return _make_pose(points, frame, where)


def _check_points(arr, where: str) -> np.ndarray:
    if hasattr(arr, "detach"):
        arr = arr.detach().cpu().numpy()
    points = np.array(arr, dtype=np.float64)
    if points.shape != (NUM_JOINTS, 2):
        raise MotionPriorError(f"{where}: points must have shape (20, 2) pixels; got {points.shape}")
    for i, (u, v) in enumerate(points):
        if np.isnan(u) != np.isnan(v):
            raise MotionPriorError(f"{where}: point '{JOINT_NAMES[i]}' has one NaN coordinate ({u}, {v}); use NaN for both or neither")
        if np.isinf(u) or np.isinf(v):
            raise MotionPriorError(f"{where}: point '{JOINT_NAMES[i]}' is infinite ({u}, {v})")
    return points


def _similarity(src: np.ndarray, dst: np.ndarray, mirror: bool) -> tuple[complex, complex, float]:
    """Least-squares ``dst ~ a * src + b`` in complex form (a = scale * rotation), and its residual."""
    p = src[:, 0] + 1j * src[:, 1]
    if mirror:
        p = -np.conj(p)  # u -> -u: the template seen from behind
    q = dst[:, 0] + 1j * dst[:, 1]
    pc, qc = p - p.mean(), q - q.mean()
    a = complex((qc * np.conj(pc)).sum() / (np.abs(pc) ** 2).sum())
    b = complex(q.mean() - a * p.mean())
    res = float((np.abs(a * p + b - q) ** 2).sum())
    return a, b, res


def complete_pose(points, allow_mirror: bool = True, template: np.ndarray | None = None) -> np.ndarray:
    """Fill the missing points of a pose from body proportions.

    A similarity (scale, rotation, translation) maps :data:`TEMPLATE_POSE` onto the given
    points by least squares; the missing points are taken from the mapped template, the given
    ones are kept exactly. With ``allow_mirror`` the template seen from behind (left and right
    swapped on the image) is also fitted and used when its residual is under half the
    front view's, so a person facing away gets their limbs on the correct side; a tie (e.g.
    only central points given) keeps the front view.

    Args:
        points: ``(20, 2)`` pixels, NaN rows for the missing points; at least 2 given.
        allow_mirror: also try the back view.
        template: ``(20, 2)`` another complete reference pose (default :data:`TEMPLATE_POSE`).

    Returns:
        ``(20, 2)`` float64 pixels, all finite.

    Example:
        >>> import numpy as np
        >>> pts = np.full((20, 2), np.nan)
        >>> pts[0], pts[2] = (100, 200), (100, 140)    # pelvis, neck
        >>> full = complete_pose(pts)
        >>> bool(full[4, 0] > 100)                     # l_shoulder on the image right
        True
    """
    where = "complete_pose"
    pts = _check_points(points, where)
    tmpl = TEMPLATE_POSE if template is None else _check_points(template, f"{where} template")
    if np.isnan(tmpl).any():
        raise MotionPriorError(f"{where}: the template must give all 20 points")
    known = ~np.isnan(pts[:, 0])
    if known.sum() < 2:
        names = [JOINT_NAMES[i] for i in np.flatnonzero(known)]
        raise MotionPriorError(
            f"{where}: need at least 2 given points to fix the body's size and direction; got {len(names)} {names}"
        )
    spread = np.abs(pts[known] - pts[known].mean(0)).max()
    if not spread > 1e-9:
        raise MotionPriorError(f"{where}: the given points all coincide at {pts[known][0].tolist()}; the body's size is undefined")
    a, b, res = _similarity(tmpl[known], pts[known], mirror=False)
    mirror = False
    if allow_mirror:
        am, bm, resm = _similarity(tmpl[known], pts[known], mirror=True)
        if resm < 0.5 * res:
            a, b, mirror = am, bm, True
    p = tmpl[:, 0] + 1j * tmpl[:, 1]
    if mirror:
        p = -np.conj(p)
    q = a * p + b
    out = np.stack([q.real, q.imag], axis=1)
    out[known] = pts[known]
    return out


def _init_dict(points: np.ndarray, frame: int) -> dict:
    return {
        "frame": int(frame),
        "points": {JOINT_NAMES[i]: [float(u), float(v)] for i, (u, v) in enumerate(points) if not np.isnan(u)},
    }


def _format_init(data: dict) -> str:
    """JSON with one point per line, coordinates rounded to 0.001 px."""
    rows = [f'  {json.dumps(name)}: [{round(u, 3)!r}, {round(v, 3)!r}]' for name, (u, v) in data["points"].items()]
    return '{\n "frame": %d,\n "points": {\n%s\n }\n}\n' % (data["frame"], ",\n".join(rows))


def write_init(path: str | os.PathLike, points, frame: int = 0, image_size: tuple[int, int] | None = None) -> Path:
    """Write an init file atomically; NaN points are left out, coordinates rounded to 0.001 px.

    Args:
        path: the JSON file to write.
        points: ``(20, 2)`` pixels ``(u, v)``, NaN rows for points not given.
        frame: the video frame (0-based) of the points.
        image_size: ``(height, width)``; when given, every point must lie in the frame.

    Returns:
        the path written.

    Example:
        >>> import numpy as np, tempfile, os
        >>> pts = np.full((20, 2), np.nan); pts[0] = (160, 120)
        >>> out = write_init(os.path.join(tempfile.mkdtemp(), "init.json"), pts, frame=2)
        >>> read_init(out).points[0].tolist()
        [160.0, 120.0]
    """
    init = init_from_array(points, frame, image_size)
    text = _format_init(init.to_dict())

    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)

    return atomic_write(path, write)


def init_from_keypoints(kp, frame: int = 0, min_confidence: float = 0.5) -> dict:
    """An init file's content from a detector's frame.

    Points below ``min_confidence``, undetected, or outside the frame are left out.

    Args:
        kp: a :class:`~motionprior.io.keypoints2d.Keypoints2D` (``points`` ``(T, 20, 2)``).
        frame: which frame (0-based).
        min_confidence: the lowest confidence kept, in ``[0, 1]``.

    Returns:
        ``{"frame": frame, "points": {name: [u, v]}}`` (pixels), ready for :func:`read_init`.

    Example:
        >>> import os
        >>> from motionprior.io.keypoints2d import load_mediapipe_json
        >>> kp = load_mediapipe_json(os.environ["MOTIONPRIOR_DATA"]     # doctest: +SKIP
        ...     + "/video/taiji/pseudo_labels/taiji.mediapipe_pose_full.json")
        >>> init = read_init(init_from_keypoints(kp, 0), kp.image_size)  # doctest: +SKIP
    """
    where = getattr(kp, "source", "keypoints")
    frame = _check_frame(frame, where)
    n = int(kp.points.shape[0])
    if frame >= n:
        raise MotionPriorError(f"{where}: frame {frame} is past the end; the file has {n} frames (0..{n - 1})")
    if not (isinstance(min_confidence, (int, float)) and 0.0 <= min_confidence <= 1.0):
        raise MotionPriorError(f"init_from_keypoints: min_confidence must be in [0, 1]; got {min_confidence!r}")
    pts = np.asarray(kp.points[frame], dtype=np.float64).copy()
    conf = np.asarray(kp.confidence[frame])
    w, h = (np.inf, np.inf) if kp.image_size is None else (kp.width, kp.height)
    inside = (pts[:, 0] >= -0.5) & (pts[:, 0] <= w - 0.5) & (pts[:, 1] >= -0.5) & (pts[:, 1] <= h - 0.5)
    keep = np.isfinite(pts).all(1) & (conf >= min_confidence) & inside
    if not keep.any():
        raise MotionPriorError(
            f"{where}: frame {frame} has no point with confidence >= {min_confidence} inside the frame"
            + (" (nothing was detected there)" if np.isnan(pts).all() else "")
        )
    pts[~keep] = np.nan
    return _init_dict(pts, frame)


# Colours, RGB.
_GIVEN = (40, 230, 40)
_FILLED = (255, 170, 0)
_SIDE = {"l": (80, 160, 255), "r": (255, 70, 70), "c": (235, 235, 235)}
_POLYGON = (0, 230, 230)


def _side(name: str) -> str:
    return name[0] if name[:2] in ("l_", "r_") else "c"


def draw_init(image, points, path: str | os.PathLike, polygons: Sequence | None = None,
              given=None, scale: int | None = None, labels: bool = True) -> Path:
    """Write a PNG of the points and the stick figure over a video frame (atomically).

    Bones are coloured by side (person's left blue, right red, centre white); given points are
    green dots, filled-in points orange rings; names in small type beside the points;
    ``polygons`` (e.g. the body model's patches) as cyan outlines. NaN points and their bones
    are not drawn.

    Args:
        image: ``(H, W, 3)`` uint8 RGB (or ``(H, W)`` grey) frame.
        points: ``(20, 2)`` pixels ``(u, v)`` in the frame's resolution.
        path: the PNG to write.
        polygons: sequence of ``(N, 2)`` pixel outlines (or an ``(Q, N, 2)`` array/tensor).
        given: ``(20,)`` bool, which points were given (default: every finite point).
        scale: integer enlargement of the picture (default: the smallest making its shorter
            side at least 480 px, so names stay legible on small videos).
        labels: write the point names.

    Returns:
        the path written.

    Example:
        >>> import numpy as np, tempfile, os
        >>> from motionprior.tracker.init import TEMPLATE_POSE
        >>> img = np.zeros((240, 320, 3), np.uint8)
        >>> pts = TEMPLATE_POSE * 200 + (160, 20)
        >>> out = draw_init(img, pts, os.path.join(tempfile.mkdtemp(), "init.png"))
        >>> out.suffix
        '.png'
    """
    import cv2

    where = "draw_init"
    img = np.asarray(image)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise MotionPriorError(f"{where}: image must be (H, W, 3) uint8 RGB; got shape {img.shape}, dtype {img.dtype}")
    pts = _check_points(points, where)
    finite = ~np.isnan(pts[:, 0])
    given = finite if given is None else np.asarray(given, dtype=bool)
    if given.shape != (NUM_JOINTS,):
        raise MotionPriorError(f"{where}: given must be a (20,) bool mask; got shape {given.shape}")
    h, w = img.shape[:2]
    if scale is None:
        scale = max(1, math.ceil(480 / min(h, w)))
    if not (isinstance(scale, int) and scale >= 1):
        raise MotionPriorError(f"{where}: scale must be a positive integer; got {scale!r}")
    polys = []
    for k, poly in enumerate(polygons if polygons is not None else []):
        if hasattr(poly, "detach"):
            poly = poly.detach().cpu().numpy()
        poly = np.asarray(poly, dtype=np.float64)
        if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 2:
            raise MotionPriorError(f"{where}: polygon {k} must be (N, 2) pixels with N >= 2; got shape {poly.shape}")
        polys.append(poly)

    canvas = cv2.resize(img, (w * scale, h * scale), interpolation=cv2.INTER_LINEAR) if scale > 1 else img.copy()
    canvas = np.ascontiguousarray(canvas[..., ::-1])  # BGR for cv2
    bgr = lambda c: (int(c[2]), int(c[1]), int(c[0]))  # noqa: E731
    shift = 4  # sub-pixel drawing: coordinates in 1/16 px

    def fx(p):
        # pixel centre u of the source lands at (u + 0.5) * scale - 0.5 in the enlarged picture
        return tuple(int(round(((c + 0.5) * scale - 0.5) * (1 << shift))) for c in p)

    unit = min(canvas.shape[:2]) / 480  # marks and type grow with the picture
    lw = max(1, round(1.5 * unit))
    for poly in polys:
        if np.isfinite(poly).all():
            cv2.polylines(canvas, [np.array([fx(p) for p in poly], np.int32)], True, bgr(_POLYGON), lw,
                          cv2.LINE_AA, shift)
    for c, p in BONES:
        if finite[c] and finite[p]:
            cv2.line(canvas, fx(pts[c]), fx(pts[p]), bgr(_SIDE[_side(JOINT_NAMES[c])]), lw + 1, cv2.LINE_AA, shift)
    r = max(2, round(4 * unit))
    for i in np.flatnonzero(finite):
        if given[i]:
            cv2.circle(canvas, fx(pts[i]), r << shift, bgr(_GIVEN), -1, cv2.LINE_AA, shift)
        else:
            cv2.circle(canvas, fx(pts[i]), r << shift, bgr(_FILLED), max(1, lw), cv2.LINE_AA, shift)
    if labels:
        font, fs = cv2.FONT_HERSHEY_SIMPLEX, float(np.clip(0.4 * unit, 0.3, 0.8))
        for i in np.flatnonzero(finite):
            u, v = ((pts[i] + 0.5) * scale - 0.5)
            tw = cv2.getTextSize(JOINT_NAMES[i], font, fs, 1)[0][0]
            x = u + r + 2 if _side(JOINT_NAMES[i]) != "r" else u - r - 2 - tw  # r_ names outward (image left)
            if x + tw > canvas.shape[1]:
                x = u - r - 2 - tw
            if x < 0:
                x = u + r + 2
            org = (int(round(x)), int(round(v + 4)))
            colour = _GIVEN if given[i] else _FILLED
            cv2.putText(canvas, JOINT_NAMES[i], org, font, fs, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(canvas, JOINT_NAMES[i], org, font, fs, bgr(colour), 1, cv2.LINE_AA)

    ok, buf = cv2.imencode(".png", canvas)
    if not ok:
        raise MotionPriorError(f"{where}: OpenCV could not encode the PNG for {path}")

    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            f.write(buf.tobytes())

    return atomic_write(path, write, suffix=".png")
