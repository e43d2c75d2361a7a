"""The 3D result seen from a turning viewpoint (OpenCV, fast per frame) and a one-page summary
figure of a reconstruction (matplotlib, Agg, no display needed).

Joints are in the **camera** frame: metres, x right, y down, z away from the camera. The
virtual camera of :func:`project_view` is orthographic; at ``yaw = 0`` and ``elevation = 0`` it
is the original camera (u grows with x, v grows with y). A positive ``yaw`` carries the virtual
camera round the vertical (y) axis towards the real camera's left (at 90 degrees it looks along
+x), so the figure is seen turning; a positive ``elevation`` raises it to look down on the
ground.

Example:
    >>> import numpy as np
    >>> img = draw_skeleton_3d(np.zeros((20, 3)), yaw=0.0, size=(64, 64), scale=100.0)
    >>> img.shape, img.dtype
    ((64, 64, 3), dtype('uint8'))
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import MotionPriorError
from ..skeleton import BONES, JOINT_INDEX, JOINT_NAMES, NUM_JOINTS
from ..synth.rotations import rot_x, rot_y
from .overlay import _colour  # one palette for 2D and 3D
from .stick import fit_axes

_BACKGROUND = (18, 20, 28)
_GRID, _GRID_AXIS = (52, 56, 70), (78, 84, 104)
_FEET = tuple(JOINT_INDEX[n] for n in ("l_ankle", "l_toe", "r_ankle", "r_toe"))
#: Default look-down angle of the 3D panel (radians), so the ground grid reads as a plane.
DEFAULT_ELEVATION = float(np.radians(15.0))


def _real(name: str, value) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise MotionPriorError(f"{name} must be a real number; got {value!r}") from None
    if not np.isfinite(out):
        raise MotionPriorError(f"{name} must be finite; got {value!r}")
    return out


def _size(size) -> tuple[int, int]:
    try:
        h, w = (int(s) for s in size)
    except (TypeError, ValueError):
        raise MotionPriorError(f"size must be (H, W) pixels; got {size!r}") from None
    if h < 1 or w < 1:
        raise MotionPriorError(f"size must be positive (H, W) pixels; got {size!r}")
    return h, w


def _pose(joints, name: str = "joints") -> np.ndarray:
    arr = np.asarray(joints, dtype=np.float64)
    if arr.ndim != 2 or arr.shape != (NUM_JOINTS, 3):
        raise MotionPriorError(f"{name} must be a ({NUM_JOINTS}, 3) array of camera-frame metres; "
                               f"got shape {tuple(arr.shape)}")
    return arr


def _sequence(joints3d, name: str = "joints3d") -> np.ndarray:
    arr = np.asarray(joints3d, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] != (NUM_JOINTS, 3) or arr.shape[0] < 1:
        raise MotionPriorError(f"{name} must be a (T, {NUM_JOINTS}, 3) array of camera-frame metres "
                               f"with T >= 1; got shape {tuple(arr.shape)}")
    if not np.isfinite(arr).all(-1).any():
        raise MotionPriorError(f"{name} has no finite joint")
    return arr


def _view_rotation(yaw: float, elevation: float) -> np.ndarray:
    """``(3, 3)`` taking camera-frame offsets to view coordinates (x right, y down, z depth)."""
    return rot_x(elevation) @ rot_y(-yaw)


def _to_view(points: np.ndarray, yaw: float, centre: np.ndarray, elevation: float) -> np.ndarray:
    return (np.asarray(points, np.float64) - centre) @ _view_rotation(yaw, elevation).T


def project_view(joints, yaw: float, centre, scale: float, size, elevation: float = 0.0) -> np.ndarray:
    """Pixels of ``joints (J, 3)`` (camera frame, metres) in the virtual orthographic view.

    The view is turned by ``yaw`` radians about the vertical (camera y) axis and tilted down by
    ``elevation`` radians, both around ``centre (3,)``, which lands in the middle of an image of
    ``size = (H, W)``; ``scale`` is pixels per metre. At ``yaw = elevation = 0`` this is the
    original camera: ``u = W/2 + scale * (x - cx)``, ``v = H/2 + scale * (y - cy)``.

    Returns:
        ``(J, 2)`` float pixels ``(u, v)`` (non-finite joints stay non-finite).

    Example:
        >>> import numpy as np
        >>> p = project_view(np.array([[0.5, 0.0, 0.0]]), np.pi / 2, np.zeros(3), 100.0, (100, 200))
        >>> np.round(p, 6) + 0.0
        array([[100.,  50.]])
    """
    h, w = _size(size)
    pts = np.asarray(joints, np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise MotionPriorError(f"joints must be a (J, 3) array; got shape {tuple(pts.shape)}")
    centre = np.asarray(centre, np.float64).reshape(-1)
    if centre.shape != (3,):
        raise MotionPriorError(f"centre must be a (3,) point; got shape {centre.shape}")
    view = _to_view(pts, _real("yaw", yaw), centre, _real("elevation", elevation))
    return _real("scale", scale) * view[:, :2] + np.array([w / 2.0, h / 2.0])


def _fit(joints: np.ndarray, size: tuple[int, int], elevation: float) -> tuple[np.ndarray, float]:
    """Centre and scale that keep ``joints (..., 3)`` in view from every yaw."""
    pts = joints.reshape(-1, 3)
    pts = pts[np.isfinite(pts).all(-1)]
    lo, hi = pts.min(0), pts.max(0)
    centre = (lo + hi) / 2.0
    radius = max(float(np.hypot(pts[:, 0] - centre[0], pts[:, 2] - centre[2]).max()), 0.25)
    half_height = max((hi[1] - lo[1]) / 2.0, 0.25)
    h, w = size
    # the look-down tilt mixes depth into height: leave room for the radius in v as well
    tilt = abs(np.sin(elevation))
    scale = 0.9 * min(w / (2.0 * radius), h / (2.0 * (half_height + tilt * radius)))
    return centre, float(scale)


def _ground(joints: np.ndarray) -> float:
    """The lowest foot height (largest y, as y points down) of ``joints (..., J, 3)``."""
    feet = joints[..., _FEET, 1]
    feet = feet[np.isfinite(feet)]
    if feet.size == 0:
        all_y = joints[..., 1]
        feet = all_y[np.isfinite(all_y)]
    return float(feet.max())


def _draw_grid(img, yaw, centre, scale, size, ground_y, elevation, spacing=0.5) -> None:
    import cv2

    h, w = size
    reach = 0.5 * min(h, w) / scale                  # metres from the centre to the nearest edge
    n = int(min(max(np.ceil(reach / spacing), 2), 8))
    ticks = np.arange(-n, n + 1) * spacing
    cx, cz = centre[0], centre[2]
    lo, hi = -n * spacing, n * spacing
    ends = np.array([[[cx + t, ground_y, cz + lo], [cx + t, ground_y, cz + hi],
                      [cx + lo, ground_y, cz + t], [cx + hi, ground_y, cz + t]] for t in ticks])   # (n, 4, 3)
    uv = np.rint(project_view(ends.reshape(-1, 3), yaw, centre, scale, size, elevation)).astype(int).reshape(-1, 2, 2)
    for k, (p, q) in enumerate(uv):
        colour = _GRID_AXIS if ticks[k // 2] == 0 else _GRID
        cv2.line(img, tuple(int(c) for c in p), tuple(int(c) for c in q), colour, 1, cv2.LINE_AA)


def draw_skeleton_3d(joints, yaw: float, size=(240, 240), *, centre=None, scale=None, ground_y=None,
                     elevation: float = DEFAULT_ELEVATION) -> np.ndarray:
    """Render one 3D pose as a stick figure seen from a turned virtual camera.

    Args:
        joints: ``(J, 3)`` camera-frame metres (x right, y down, z away); non-finite joints are
            left out.
        yaw: view turn about the vertical axis, radians (see :func:`project_view`).
        size: ``(H, W)`` of the image.
        centre: ``(3,)`` point at the middle of the image; the pose's bounding-box centre when
            ``None``.
        scale: pixels per metre; fitted to this pose when ``None``.
        ground_y: height of the ground plane (camera y, metres) for the grid; this pose's lowest
            foot when ``None``.
        elevation: look-down angle, radians (0 puts the ground grid edge-on).

    Returns:
        ``(H, W, 3)`` uint8 RGB on a dark background: ground grid, bones coloured by side (the
        person's left blue, right orange, centre green), nearer bones drawn later, thicker and
        brighter, joints as dots.
    """
    import cv2

    h, w = _size(size)
    joints = _pose(joints)
    yaw = _real("yaw", yaw)
    elevation = _real("elevation", elevation)
    img = np.empty((h, w, 3), np.uint8)
    img[:] = _BACKGROUND
    ok = np.isfinite(joints).all(-1)
    if not ok.any():
        return img
    if centre is None or scale is None:
        fit_centre, fit_scale = _fit(joints, (h, w), elevation)
        centre = fit_centre if centre is None else centre
        scale = fit_scale if scale is None else scale
    centre = np.asarray(centre, np.float64).reshape(-1)
    if centre.shape != (3,) or not np.isfinite(centre).all():
        raise MotionPriorError(f"centre must be a finite (3,) point; got {centre!r}")
    scale = _real("scale", scale)
    if scale <= 0:
        raise MotionPriorError(f"scale must be positive pixels per metre; got {scale}")
    ground_y = _ground(joints) if ground_y is None else _real("ground_y", ground_y)

    _draw_grid(img, yaw, centre, scale, (h, w), ground_y, elevation)

    safe = np.where(ok[:, None], joints, centre)
    view = _to_view(safe, yaw, centre, elevation)
    uv = scale * view[:, :2] + np.array([w / 2.0, h / 2.0])
    depth = view[:, 2]
    live = depth[ok]
    near, far = float(live.min()), float(live.max())
    span = max(far - near, 1e-6)
    base = max(1, int(round(min(h, w) / 120)))

    # painter's order: bones at their mid depth, joint dots just in front of their bones
    items = [(0.5 * (depth[c] + depth[p]), 0, c, p) for c, p in BONES if ok[c] and ok[p]]
    items += [(depth[j] - 1e-4, 1, j, j) for j in range(NUM_JOINTS) if ok[j]]
    items.sort(key=lambda it: -it[0])
    for z, kind, a, b in items:
        closeness = min(max((far - z) / span, 0.0), 1.0)   # 0 farthest .. 1 nearest
        shade = 0.55 + 0.45 * closeness
        colour = tuple(int(round(v * shade)) for v in _colour(JOINT_NAMES[a]))
        pa = tuple(int(round(c)) for c in uv[a])
        if kind == 0:
            pb = tuple(int(round(c)) for c in uv[b])
            cv2.line(img, pb, pa, colour, base + 1 + int(round(2 * closeness)), cv2.LINE_AA)
        else:
            cv2.circle(img, pa, base + 1 + int(round(closeness)), colour, -1, cv2.LINE_AA)
    return img


def turntable_video(frames, joints3d, *, degrees_per_frame: float = 2.0, start_yaw: float = 0.0,
                    panel_width: int | None = None, elevation_deg: float = 15.0) -> np.ndarray:
    """Video frames beside the 3D result seen from a steadily turning viewpoint.

    Args:
        frames: ``(T, H, W, 3)`` uint8 RGB.
        joints3d: ``(T, J, 3)`` camera-frame metres, one pose per frame.
        degrees_per_frame: view turn per frame; frame ``t`` is seen from
            ``yaw = start_yaw + t * degrees_per_frame``.
        start_yaw: the first frame's view yaw, radians (0 = the real camera's view).
        panel_width: width ``W3`` of the 3D panel; ``H`` (square) when ``None``.
        elevation_deg: the panel's look-down angle.

    Returns:
        ``(T, H, W + W3, 3)`` uint8 RGB: the frame on the left (unchanged), the 3D panel on the
        right with one centre, scale and ground height for the whole sequence, labelled
        ``"3D, view yaw N deg"``.
    """
    import cv2

    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8 or frames.shape[0] < 1:
        raise MotionPriorError(f"frames must be a (T, H, W, 3) uint8 RGB array with T >= 1; got shape "
                               f"{tuple(frames.shape)}, dtype {frames.dtype}")
    joints3d = _sequence(joints3d)
    if joints3d.shape[0] != frames.shape[0]:
        raise MotionPriorError(f"joints3d has {joints3d.shape[0]} frames but frames has {frames.shape[0]}")
    step = _real("degrees_per_frame", degrees_per_frame)
    start = _real("start_yaw", start_yaw)
    elevation = np.radians(_real("elevation_deg", elevation_deg))
    T, h, w = frames.shape[:3]
    w3 = h if panel_width is None else int(panel_width)
    if w3 < 1:
        raise MotionPriorError(f"panel_width must be a positive number of pixels; got {panel_width!r}")
    centre, scale = _fit(joints3d, (h, w3), elevation)
    ground_y = _ground(joints3d)
    font = max(0.3, 0.4 * h / 240)
    out = np.empty((T, h, w + w3, 3), np.uint8)
    out[:, :, :w] = frames
    for t in range(T):
        yaw = start + np.radians(t * step)
        panel = draw_skeleton_3d(joints3d[t], yaw, (h, w3), centre=centre, scale=scale,
                                 ground_y=ground_y, elevation=elevation)
        deg = int(round(np.degrees(yaw))) % 360
        cv2.putText(panel, f"3D, view yaw {deg} deg", (5, int(18 * h / 240)), cv2.FONT_HERSHEY_SIMPLEX,
                    font, (235, 235, 235), 1, cv2.LINE_AA)
        out[t, :, w:] = panel
    return out


# ---------------------------------------------------------------------------------------------
# summary figure

_SERIES = (("l_wrist", "-"), ("r_wrist", "-"), ("l_ankle", "--"), ("r_ankle", "--"))


def _per_frame(name: str, value, T: int, trailing: tuple[int, ...]) -> np.ndarray | None:
    if value is None:
        return None
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    arr = np.asarray(value, dtype=np.float64)
    want = (T, NUM_JOINTS) + trailing
    if arr.shape != want:
        raise MotionPriorError(f"{name} must have shape {want} to match joints3d; got {tuple(arr.shape)}")
    return arr


def _stick_view(ax, poses: np.ndarray, hor: int, ver: int, flip_ver: bool, title: str) -> None:
    """Stick figures of ``poses (K, J, 3)`` on one axis pair, colours by side, fading in time."""
    from matplotlib.collections import LineCollection

    K = poses.shape[0]
    child, parent = np.array(BONES).T
    colours = np.array([_colour(JOINT_NAMES[c]) for c in child], np.float64) / 255.0
    sign = -1.0 if flip_ver else 1.0
    pts_all = []
    for k in range(K):
        alpha = 0.35 + 0.65 * (k + 1) / K
        a = np.stack([poses[k, child, hor], sign * poses[k, child, ver]], -1)
        b = np.stack([poses[k, parent, hor], sign * poses[k, parent, ver]], -1)
        segs = np.stack([a, b], 1)
        keep = np.isfinite(segs).all((1, 2))
        rgba = np.concatenate([colours, np.full((len(child), 1), alpha)], 1)
        ax.add_collection(LineCollection(segs[keep], colors=rgba[keep], linewidths=1.2))
        pts_all.append(segs[keep].reshape(-1, 2))
    fit_axes(ax, np.concatenate(pts_all) if pts_all else np.zeros((0, 2)), 0.1, title, 8)


def summary_figure(joints3d, joint_std=None, points2d=None, confidence=None, fps: float = 30.0):
    """One-page summary of a 3D reconstruction.

    Args:
        joints3d: ``(T, J, 3)`` camera-frame metres.
        joint_std: ``(T, J)`` posterior std, metres, or ``None``.
        points2d: ``(T, J, 2)`` tracked pixels, or ``None``; points that are not finite count
            as confidence 0 (without ``confidence``, the fraction of finite points is shown).
        confidence: ``(T, J)`` 2D confidence in [0, 1], or ``None``.
        fps: frames per second, for the time axis.

    Returns:
        a matplotlib ``Figure`` (Agg; no display) with 5 panels: mean posterior std (mm) and
        mean 2D confidence over time (confidence on a twin axis when both are given, so 6 axes
        then), wrist and ankle depth (z) over time, and front (x-y), side (z-y) and top (x-z)
        stick figures of a few frames (left blue, right orange; later frames darker).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure  # no pyplot: no global figure state, no display

    joints3d = _sequence(joints3d)
    T = joints3d.shape[0]
    fps = _real("fps", fps)
    if fps <= 0:
        raise MotionPriorError(f"fps must be positive; got {fps}")
    std = _per_frame("joint_std", joint_std, T, ())
    pts2d = _per_frame("points2d", points2d, T, (2,))
    conf = _per_frame("confidence", confidence, T, ())
    t = np.arange(T) / fps

    fig = Figure(figsize=(9.0, 6.0), dpi=80)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, 6, height_ratios=(1.0, 1.25))
    ax_q = fig.add_subplot(gs[0, 0:3])
    ax_z = fig.add_subplot(gs[0, 3:6])
    views = [fig.add_subplot(gs[1, 2 * i:2 * i + 2]) for i in range(3)]

    # (1) uncertainty and 2D confidence
    quality = None
    if conf is not None:
        quality = conf.copy()
        if pts2d is not None:
            quality[~np.isfinite(pts2d).all(-1)] = 0.0
        quality_label = "mean 2D confidence"
    elif pts2d is not None:
        quality = np.isfinite(pts2d).all(-1).astype(np.float64)
        quality_label = "2D points found (fraction)"
    if std is not None:
        ax_q.plot(t, 1000.0 * np.nanmean(std, 1), color="tab:purple", lw=1.2)
        ax_q.set_ylabel("mean posterior std (mm)", color="tab:purple", fontsize=8)
        ax_q.set_ylim(bottom=0)
        ax_c = ax_q.twinx() if quality is not None else None
    else:
        ax_c = ax_q if quality is not None else None
    if ax_c is not None:
        ax_c.plot(t, np.nanmean(quality, 1), color="tab:gray", lw=1.0)
        ax_c.set_ylim(0.0, 1.05)
        ax_c.set_ylabel(quality_label, color="tab:gray", fontsize=8)
    if std is None and quality is None:
        ax_q.text(0.5, 0.5, "no posterior std or 2D confidence given", ha="center", va="center",
                  transform=ax_q.transAxes, fontsize=8)
    ax_q.set_xlabel("time (s)", fontsize=8)
    ax_q.set_title("uncertainty and 2D confidence", fontsize=9)

    # (2) depth of the wrists and ankles
    for name, style in _SERIES:
        colour = np.array(_colour(name)) / 255.0
        ax_z.plot(t, joints3d[:, JOINT_INDEX[name], 2], style, color=colour, lw=1.1, label=name)
    ax_z.set_xlabel("time (s)", fontsize=8)
    ax_z.set_ylabel("depth z (m, away from camera)", fontsize=8)
    ax_z.set_title("wrist and ankle depth", fontsize=9)
    ax_z.legend(fontsize=7, ncol=2, loc="best")

    for ax in [ax_q, ax_z] + ([ax_c] if ax_c is not None and ax_c is not ax_q else []):
        ax.tick_params(labelsize=7)

    # (3) front, side and top views of a few frames (camera frame: y down, so flip it to draw)
    keep = np.unique(np.linspace(0, T - 1, min(T, 4)).round().astype(int))
    poses = joints3d[keep]
    _stick_view(views[0], poses, 0, 1, True, "front (x right, up)")
    _stick_view(views[1], poses, 2, 1, True, "side (z away, up)")
    _stick_view(views[2], poses, 0, 2, False, "top (x right, z away)")
    fig.suptitle(f"3D summary: {T} frames at {fps:g} fps; frames {', '.join(map(str, keep))}", fontsize=9)
    fig.tight_layout()
    return fig


def save_figure(fig, path: str | os.PathLike):
    """Write ``fig`` to ``path`` as a PNG, atomically, then close it (release its memory).

    Returns:
        the ``Path`` written.
    """
    from ..atomic import atomic_write

    if not hasattr(fig, "savefig"):
        raise MotionPriorError(f"fig must be a matplotlib Figure; got {type(fig).__name__}")
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"), suffix=".png")
    finally:
        _close(fig)


def _close(fig) -> None:
    import sys

    plt = sys.modules.get("matplotlib.pyplot")     # close it there only if pyplot manages it
    if plt is not None:
        plt.close(fig)
    fig.clear()


def floor_plan_figure(world_joints, fps: float = 30.0, camera_height: float | None = None,
                      focal: float | None = None, image_width: int | None = None):
    """The root's path on the floor, seen from above, with the camera.

    Args:
        world_joints: ``(T, J, 3)`` metres in the world frame of
            :class:`~motionprior.camera.FittedCamera` (Y up, the camera at ``x = z = 0``
            looking along ``-Z``).
        fps: frames per second (the colour runs over time, ticks every second).
        camera_height: the lens's height above the ground, metres, for the title.
        focal, image_width: pixels: draw the camera's horizontal field of view.

    Returns:
        a matplotlib ``Figure`` (Agg): the pelvis's ``(x, -z)`` path coloured by time, a dot per
        second, the feet's lowest points, and the camera with its field of view.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    world = _sequence(world_joints, "world_joints")
    fps = _real("fps", fps)
    T = world.shape[0]
    fig = Figure(figsize=(5.5, 5.0), dpi=80)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    pelvis = world[:, JOINT_INDEX["pelvis"]]
    x, d = pelvis[:, 0], -pelvis[:, 2]                   # d: distance ahead of the camera
    sc = ax.scatter(x, d, c=np.arange(T) / fps, cmap="viridis", s=6)
    sec = np.arange(0, T, max(1, int(round(fps))))
    ax.plot(x[sec], d[sec], "k.", ms=4)
    for side, colour in (("l", "tab:blue"), ("r", "tab:orange")):
        foot = world[:, JOINT_INDEX[f"{side}_ankle"]]
        ax.plot(foot[:, 0], -foot[:, 2], ".", color=colour, ms=1.5, alpha=0.5)
    ax.plot([0.0], [0.0], "ks", ms=7)
    reach = float(np.nanmax(np.abs(np.concatenate([x, d])))) if T else 1.0
    if focal is not None and image_width is not None:
        half = float(np.arctan(0.5 * image_width / focal))
        r = 1.1 * max(reach, 1.0)
        for s in (-1.0, 1.0):
            ax.plot([0.0, s * r * np.sin(half)], [0.0, r * np.cos(half)], "k--", lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m, right of the camera)", fontsize=8)
    ax.set_ylabel("distance ahead of the camera (m)", fontsize=8)
    ax.grid(True, lw=0.3)
    ax.tick_params(labelsize=7)
    fig.colorbar(sc, ax=ax, label="time (s)")
    title = "floor plan: pelvis path (dots every second), ankles, camera (square)"
    if camera_height is not None and np.isfinite(camera_height):
        title += f"\ncamera {camera_height:.2f} m above the ground"
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    return fig
