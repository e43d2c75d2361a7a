"""Foot contacts and the removal of foot slip along the line of sight (paper §4.1).

Under orthographic projection the depth of a reconstructed snippet is known only up to an
offset, so a stitched reconstruction drifts rigidly along the line of sight and planted feet
slide. Howe, Leventon & Freeman (1999, §4.1): "This slipping can be corrected by enforcing
ground-contact constraints." This module does that in two functions:

* :func:`detect_contacts` finds the frames where each foot is planted, from the speed of the
  ankle and toe and their height above the floor along the world vertical. A first pass uses
  the image-plane speed only (the observed coordinates ``x_c, y_c``, free of the depth drift);
  a second one removes the drift those contacts imply and uses the full 3D speed, which tells
  a foot swinging along the line of sight from a planted one;
* :func:`remove_slip` solves for a smooth per-frame rigid translation along the camera ``z`` axis
  that keeps the planted feet still in depth (step 1; the 2D projection is unchanged), and, on
  request, a small smooth translation in the ground plane that removes residual sliding (step 2;
  this does change the 2D projection). Both are banded least-squares problems solved in closed
  form (:func:`smooth_offsets`), re-weighted against wrongly marked contacts.

:func:`skating` measures foot skating in the plane orthogonal to ``up`` (it is
:func:`motionprior.metrics.foot_skating` in a frame whose Y axis is ``up``).

Frames and units: every ``joints3d`` is ``(T, 20, 3)`` in metres in the **camera** frame of
:mod:`motionprior.camera` (x right, y down, z away from the camera), joints in
:data:`~motionprior.skeleton.JOINT_NAMES` order. ``up`` is the world vertical written in camera
coordinates: ``(0, -1, 0)`` for a level camera, ``world_to_camera(theta, pitch, roll) @ (0, 1, 0)``
for a tilted one (see :func:`camera_up`). Speeds are m/s, times seconds, contacts ``(T, 2)``
booleans for the (left, right) foot.

Example:
    >>> import numpy as np, torch
    >>> from motionprior.synth import generate_motion
    >>> from motionprior.camera import to_camera
    >>> m = generate_motion("idle", num_frames=60, rng=np.random.default_rng(0))
    >>> cam = to_camera(torch.as_tensor(m.joints), torch.tensor(0.3))
    >>> drift = torch.linspace(0.0, 0.2, 60)                 # 20 cm along the line of sight
    >>> cam[..., 2] += drift[:, None]
    >>> contacts = detect_contacts(cam, fps=30.0)
    >>> bool(contacts.all())
    True
    >>> result = remove_slip(cam, contacts, fps=30.0)
    >>> bool(result.skating_after < 0.1 * result.skating_before)
    True
    >>> torch.equal(result.joints[..., :2], cam[..., :2])   # the 2D projection is untouched
    True
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import torch

from ..camera import world_to_camera
from ..errors import MotionPriorError
from ..metrics import foot_skating
from ..skeleton import JOINT_INDEX, NUM_JOINTS

#: ``(ankle, toe)`` joint indices of the (left, right) foot.
FOOT_JOINTS: tuple[tuple[int, int], tuple[int, int]] = (
    (JOINT_INDEX["l_ankle"], JOINT_INDEX["l_toe"]),
    (JOINT_INDEX["r_ankle"], JOINT_INDEX["r_toe"]),
)
_FEET = torch.tensor(FOOT_JOINTS)  # (2 feet, 2 points)

#: World vertical in the camera frame of a level camera (camera y points down).
LEVEL_UP: tuple[float, float, float] = (0.0, -1.0, 0.0)

#: Defaults of :func:`remove_slip` (also used by the refining passes of :func:`detect_contacts`):
#: smoothness time scale (s), tension, and robust scale (m/s) of the depth offset.
DEFAULT_SMOOTH, DEFAULT_TENSION, DEFAULT_OUTLIER_SPEED = 0.1, 0.01, 0.5


@dataclass(frozen=True)
class ContactResult:
    """What :func:`remove_slip` returns.

    Attributes:
        joints: ``(T, 20, 3)`` corrected joints, camera frame, metres, the input's dtype.
        contacts: ``(T, 2)`` bool, the (left, right) contacts that were enforced.
        depth_offset: ``(T,)`` metres added to every joint's camera ``z`` (step 1); zero mean.
        slide_offset: ``(T, 3)`` metres added to every joint in the ground plane (step 2;
            zeros unless ``fix_sliding``).
        skating_before, skating_after: mean horizontal speed (m/s) of the feet over the contact
            frames, in the plane orthogonal to ``up``, before and after the correction.
        up: ``(3,)`` unit world vertical in camera coordinates that was used.
    """

    joints: torch.Tensor
    contacts: torch.Tensor
    depth_offset: torch.Tensor
    slide_offset: torch.Tensor
    skating_before: float
    skating_after: float
    up: torch.Tensor


# --------------------------------------------------------------------------------------------
# input checks and small helpers


def camera_up(theta=0.0, pitch=0.0, roll=0.0) -> torch.Tensor:
    """``(3,)`` float64: the world vertical ``(0, 1, 0)`` in camera coordinates,
    ``world_to_camera(theta, pitch, roll) @ (0, 1, 0)`` (yaw does not change it)."""
    R = world_to_camera(torch.as_tensor(theta, dtype=torch.float64), pitch, roll)
    return R[..., :, 1]


def _check_joints(joints3d) -> torch.Tensor:
    if not isinstance(joints3d, torch.Tensor):
        try:
            joints3d = torch.as_tensor(joints3d)
        except (TypeError, ValueError, RuntimeError) as err:
            raise MotionPriorError(f"joints3d must be a (T, {NUM_JOINTS}, 3) array; got {type(joints3d).__name__}") from err
    if joints3d.dim() != 3 or tuple(joints3d.shape[1:]) != (NUM_JOINTS, 3):
        raise MotionPriorError(f"joints3d must have shape (T, {NUM_JOINTS}, 3) (camera frame, metres); "
                               f"got {tuple(joints3d.shape)}")
    if not joints3d.is_floating_point():
        joints3d = joints3d.to(torch.float64)
    if joints3d.shape[0] < 2:
        raise MotionPriorError(f"joints3d needs at least 2 frames to measure foot speed; got {joints3d.shape[0]}")
    if not torch.isfinite(joints3d).all():
        raise MotionPriorError("joints3d holds NaN or inf")
    return joints3d


def _check_fps(fps) -> float:
    if isinstance(fps, torch.Tensor) and fps.numel() == 1:
        fps = fps.item()
    if isinstance(fps, bool) or not isinstance(fps, numbers.Real) or not math.isfinite(fps) or fps <= 0:
        raise MotionPriorError(f"fps must be a positive number (frames per second); got {fps!r}")
    return float(fps)


def _check_up(up) -> torch.Tensor:
    try:
        u = torch.as_tensor(up, dtype=torch.float64).detach().cpu()
    except (TypeError, ValueError, RuntimeError) as err:
        raise MotionPriorError(f"up must be a 3-vector (world vertical in camera coordinates); got {up!r}") from err
    if u.shape != (3,) or not torch.isfinite(u).all():
        raise MotionPriorError(f"up must be a finite 3-vector (world vertical in camera coordinates); got {up!r}")
    n = float(u.norm())
    if n < 1e-9:
        raise MotionPriorError("up must be a non-zero 3-vector")
    return u / n


def _check_contacts(contacts, T: int) -> torch.Tensor:
    c = torch.as_tensor(contacts).detach().cpu()
    if c.shape != (T, 2):
        raise MotionPriorError(f"contacts must be (T, 2) booleans (left, right) with T = {T}; got {tuple(c.shape)}")
    if c.dtype != torch.bool:
        if not torch.isin(c, torch.tensor([0, 1], dtype=c.dtype)).all():
            raise MotionPriorError("contacts must be booleans (or 0 / 1)")
        c = c.to(torch.bool)
    return c


def _positive(name: str, value, *, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or value < 0 or (value == 0 and not allow_zero):
        raise MotionPriorError(f"{name} must be a {'non-negative' if allow_zero else 'positive'} number; got {value!r}")
    return float(value)


def _ground_basis(up: torch.Tensor) -> torch.Tensor:
    """``(2, 3)`` orthonormal rows spanning the plane orthogonal to ``up``: the camera x axis
    made horizontal (or camera z if x is vertical), then ``up x`` that."""
    ref = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
    if abs(float(ref @ up)) > 0.9:
        ref = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    g1 = ref - (ref @ up) * up
    g1 = g1 / g1.norm()
    g2 = torch.linalg.cross(up, g1)
    return torch.stack([g1, g2])


def _up_frame(up: torch.Tensor) -> torch.Tensor:
    """``(3, 3)`` rotation whose rows are ``(g1, up, g1 x up)``: camera -> a right-handed frame
    with Y along ``up``."""
    g = _ground_basis(up)
    return torch.stack([g[0], up, -g[1]])


def skating(joints3d, contacts, fps: float, up=LEVEL_UP) -> float:
    """Mean speed (m/s) of the feet in the plane orthogonal to ``up`` over frames where they are
    in ``contacts``: :func:`motionprior.metrics.foot_skating` in a frame whose Y axis is ``up``.

    Args:
        joints3d: ``(T, 20, 3)`` metres, camera frame.
        contacts: ``(T, 2)`` bool (left, right).
        fps: frames per second.
        up: world vertical in camera coordinates, ``(3,)``.
    """
    j = _check_joints(joints3d).to(torch.float64).cpu()
    fps = _check_fps(fps)
    u = _check_up(up)
    c = _check_contacts(contacts, j.shape[0])
    return float(foot_skating(j @ _up_frame(u).T, c, fps, up=1))


def gaussian_kernel(sigma: float, dtype=torch.float64) -> torch.Tensor:
    """The normalised taps ``(2 r + 1,)`` of :func:`gaussian_smooth`, ``r = ceil(3 sigma)`` frames."""
    radius = max(1, int(math.ceil(3.0 * sigma)))
    w = torch.exp(-0.5 * (torch.arange(-radius, radius + 1, dtype=dtype) / sigma) ** 2)
    return w / w.sum()


def gaussian_smooth(x: torch.Tensor, sigma: float) -> torch.Tensor:
    """Smooth ``(T, ...)`` along time with a Gaussian of ``sigma`` frames (edge-replicated)."""
    if sigma <= 0 or x.shape[0] < 2:
        return x
    w = gaussian_kernel(sigma, x.dtype)
    radius = len(w) // 2
    T = x.shape[0]
    flat = x.reshape(T, -1).T[:, None, :]  # (C, 1, T)
    flat = torch.nn.functional.pad(flat, (radius, radius), mode="replicate")
    out = torch.nn.functional.conv1d(flat, w.view(1, 1, -1))
    return out[:, 0, :].T.reshape(x.shape)


def _runs(mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Runs of equal values in a 1-D bool ``mask``: ``(starts, lengths, values)``."""
    values, lengths = torch.unique_consecutive(mask, return_counts=True)
    starts = torch.cumsum(lengths, 0) - lengths
    return starts, lengths, values


def _fill_and_prune(mask: torch.Tensor, min_gap: int, min_run: int) -> torch.Tensor:
    """Close interior ``False`` gaps shorter than ``min_gap`` frames, then drop ``True`` runs
    shorter than ``min_run`` frames; ``mask`` is ``(T,)`` bool."""
    if mask.numel() == 0:
        return mask
    starts, lengths, values = _runs(mask)
    last = len(values) - 1
    idx = torch.arange(len(values))
    short_gap = (~values) & (lengths < min_gap) & (idx > 0) & (idx < last)
    mask = torch.repeat_interleave(values | short_gap, lengths)
    starts, lengths, values = _runs(mask)
    return torch.repeat_interleave(values & (lengths >= min_run), lengths)


def _hysteresis(strong: torch.Tensor, weak: torch.Tensor) -> torch.Tensor:
    """``(T,)`` bool: the runs of ``weak`` frames that hold at least one ``strong`` frame."""
    weak = weak | strong
    starts, lengths, values = _runs(weak)
    run_id = torch.repeat_interleave(torch.arange(len(values)), lengths)
    has_strong = torch.zeros(len(values), dtype=torch.bool).index_put_((run_id,), strong, accumulate=True)
    return torch.repeat_interleave(values & has_strong, lengths)


# --------------------------------------------------------------------------------------------
# contact detection


def foot_features(joints3d, fps: float, up=LEVEL_UP, *, use_depth: bool = False,
                  smooth_s: float = 0.033, floor_percentile: float = 5.0,
                  floor_window_s: float | None = 2.0) -> tuple[torch.Tensor, torch.Tensor]:
    """The two cues :func:`detect_contacts` thresholds, per foot.

    Args:
        joints3d: ``(T, 20, 3)`` metres, camera frame.
        fps: frames per second.
        up: world vertical in camera coordinates.
        use_depth: measure speed in 3D; by default only in the image plane ``(x_c, y_c)``, which
            an orthographic reconstruction observes and whose line-of-sight drift cannot touch.
        smooth_s: standard deviation (seconds) of the Gaussian that smooths the foot
            trajectories before they are differentiated.
        floor_percentile: the floor is this percentile of the foot heights (the mean height of
            ankle and toe of either foot).
        floor_window_s: the floor is taken over a window of this many seconds around each frame
            (it then follows a slow drift of the heights, e.g. the depth drift seen through a
            pitched camera); ``None`` for one floor for the whole sequence.

    Returns:
        ``speed`` ``(T, 2)``: the larger of ankle and toe speed, m/s, each the smaller of the
        speeds over the intervals before and after the frame; ``height`` ``(T, 2)``:
        the mean height of ankle and toe along ``up`` above the floor, metres (about 0 for a
        flat planted foot).
    """
    j = _check_joints(joints3d).detach().to(torch.float64).cpu()
    fps = _check_fps(fps)
    u = _check_up(up)
    if isinstance(floor_percentile, bool) or not isinstance(floor_percentile, numbers.Real) or not 0 <= floor_percentile <= 100:
        raise MotionPriorError(f"floor_percentile must be in [0, 100]; got {floor_percentile!r}")
    _positive("smooth_s", smooth_s, allow_zero=True)
    if floor_window_s is not None:
        _positive("floor_window_s", floor_window_s)
    T = j.shape[0]
    feet = gaussian_smooth(j[:, _FEET], smooth_s * fps)  # (T, 2 feet, 2 points, 3)
    axes = 3 if use_depth else 2
    step = (feet[1:, ..., :axes] - feet[:-1, ..., :axes]).norm(dim=-1) * fps  # (T - 1, 2, 2)
    # one-sided: a point is still at t if it is still on either side of t, so a contact keeps
    # its first and last frame; both points of the foot must be still
    before = torch.cat([step[:1], step])
    after = torch.cat([step, step[-1:]])
    speed = torch.minimum(before, after).amax(-1)          # (T, 2)
    h = (feet @ u).mean(-1)                               # (T, 2) foot heights along up
    q = floor_percentile / 100.0
    if floor_window_s is None or floor_window_s * fps >= T:
        floor = torch.quantile(h.reshape(-1), q).expand(T)
    else:
        half = max(1, int(round(0.5 * floor_window_s * fps)))
        padded = torch.nn.functional.pad(h.T[None], (half, half), mode="replicate")[0]  # (2, T + 2 half)
        windows = padded.unfold(1, 2 * half + 1, 1)                                      # (2, T, W)
        floor = torch.quantile(windows.permute(1, 0, 2).reshape(T, -1), q, dim=1)
    return speed, h - floor[:, None]


def _classify(speed: torch.Tensor, height: torch.Tensor, fps: float, speed_threshold: float,
              height_margin: float, hysteresis: float, min_gap: float, min_duration: float
              ) -> torch.Tensor:
    strong = (speed < speed_threshold) & (height < height_margin)
    weak = (speed < hysteresis * speed_threshold) & (height < hysteresis * height_margin)
    min_run = max(1, int(round(min_duration * fps)))
    gap = int(round(min_gap * fps))
    out = [_fill_and_prune(_hysteresis(strong[:, s], weak[:, s]), gap, min_run) for s in range(2)]
    return torch.stack(out, 1)


def detect_contacts(joints3d, fps: float, up=LEVEL_UP, *, speed_threshold: float = 0.2,
                    height_margin: float = 0.03, min_duration: float = 0.05,
                    hysteresis: float = 1.5, min_gap: float = 0.07, refine: int = 1,
                    smooth_s: float = 0.033, floor_percentile: float = 5.0,
                    floor_window_s: float | None = 2.0, depth_smooth: float = DEFAULT_SMOOTH) -> torch.Tensor:
    """Frames where each foot is planted.

    A foot (its ankle and toe) is in contact where both points are slow and the foot is near
    the floor. The first pass measures speed only in the observed image plane ``(x_c, y_c)`` of
    the Gaussian-smoothed trajectories, so the line-of-sight drift of an orthographic
    reconstruction cannot hide a planted foot, and height along ``up`` above a floor that
    follows slow changes (:func:`foot_features`). Each of the ``refine`` further passes removes
    the depth drift that the current contacts imply (step 1 of :func:`remove_slip`) and then
    classifies again with the full 3D speed and the corrected heights, which catches a foot
    that swings along the line of sight (slow in the image) and the height drift that a pitched
    camera sees.

    Cleaning: hysteresis keeps a contact through frames that pass the looser thresholds
    ``hysteresis * speed_threshold`` and ``hysteresis * height_margin`` as long as the run holds
    a frame passing the strict ones; gaps shorter than ``min_gap`` seconds inside a contact are
    closed and contacts shorter than ``min_duration`` seconds dropped.

    Args:
        joints3d: ``(T, 20, 3)`` metres, camera frame (x right, y down, z away).
        fps: frames per second, > 0.
        up: ``(3,)`` world vertical in camera coordinates (``(0, -1, 0)`` for a level camera;
            :func:`camera_up` for a tilted one). Normalised here.
        speed_threshold: m/s; the larger of ankle and toe speed must be below it.
        height_margin: metres; the mean ankle/toe height above the floor must be below it.
        min_duration, min_gap: seconds, >= 0.
        hysteresis: >= 1, factor of the looser thresholds.
        refine: number of passes with drift removed and 3D speed (0: image plane only).
        smooth_s, floor_percentile, floor_window_s: see :func:`foot_features`.
        depth_smooth: ``smooth`` of the drift estimate in the refining passes, seconds.

    Returns:
        ``(T, 2)`` bool, (left, right).
    """
    _positive("speed_threshold", speed_threshold)
    _positive("height_margin", height_margin)
    _positive("min_duration", min_duration, allow_zero=True)
    _positive("min_gap", min_gap, allow_zero=True)
    _positive("depth_smooth", depth_smooth, allow_zero=True)
    if isinstance(hysteresis, bool) or not isinstance(hysteresis, numbers.Real) or not hysteresis >= 1:
        raise MotionPriorError(f"hysteresis must be a number >= 1; got {hysteresis!r}")
    if isinstance(refine, bool) or not isinstance(refine, int) or refine < 0:
        raise MotionPriorError(f"refine must be a non-negative integer; got {refine!r}")
    j = _check_joints(joints3d).detach().to(torch.float64).cpu()
    fps = _check_fps(fps)
    u = _check_up(up)
    opts = dict(smooth_s=smooth_s, floor_percentile=floor_percentile, floor_window_s=floor_window_s)
    rule = dict(speed_threshold=speed_threshold, height_margin=height_margin, hysteresis=hysteresis,
                min_gap=min_gap, min_duration=min_duration)
    contacts = _classify(*foot_features(j, fps, u, **opts), fps, **rule)
    for _ in range(refine):
        depth = _depth_offset(j, contacts, fps, depth_smooth, DEFAULT_TENSION, DEFAULT_OUTLIER_SPEED)
        if not depth.any():
            break
        corrected = j.clone()
        corrected[..., 2] += depth[:, None]
        contacts = _classify(*foot_features(corrected, fps, u, use_depth=True, **opts), fps, **rule)
    return contacts


# --------------------------------------------------------------------------------------------
# slip removal


def _solve_banded_spd(diag: list[float], off1: list[float], off2: list[float],
                      rhs: torch.Tensor) -> torch.Tensor:
    """Solve ``A x = rhs`` for a symmetric positive definite pentadiagonal ``A`` by banded
    Cholesky, O(T).

    Args:
        diag, off1, off2: ``A[i, i]`` (T), ``A[i + 1, i]`` (T - 1), ``A[i + 2, i]`` (T - 2).
        rhs: ``(T, K)`` float64.

    Returns:
        ``(T, K)`` float64.
    """
    T = len(diag)
    # L has diagonal l0, first sub-diagonal l1, second sub-diagonal l2 (A = L L^T); plain floats
    # with the previous rows' entries carried in locals: the loops are sequential in t
    l0, l1, l2 = [0.0] * T, [0.0] * T, [0.0] * T
    p1 = p2 = q2 = 0.0  # l1[i - 1], l2[i - 1], l2[i - 2]
    for i in range(T):
        a = diag[i] - p1 * p1 - q2 * q2
        if a <= 0.0:
            raise MotionPriorError("slip solve: the system is not positive definite (raise smooth?)")
        r = math.sqrt(a)
        l0[i] = r
        b1 = (off1[i] - p1 * p2) / r if i + 1 < T else 0.0
        b2 = off2[i] / r if i + 2 < T else 0.0
        l1[i], l2[i] = b1, b2
        q2, p1, p2 = p2, b1, b2
    out = []
    for b in rhs.T.tolist():
        y = [0.0] * T
        y1 = y2 = 0.0  # y[i - 1], y[i - 2]
        for i in range(T):
            v = b[i]
            if i:
                v -= l1[i - 1] * y1
            if i > 1:
                v -= l2[i - 2] * y2
            v /= l0[i]
            y[i], y2, y1 = v, y1, v
        x = [0.0] * T
        x1 = x2 = 0.0  # x[i + 1], x[i + 2]
        for i in range(T - 1, -1, -1):
            v = (y[i] - l1[i] * x1 - l2[i] * x2) / l0[i]
            x[i], x2, x1 = v, x1, v
        out.append(x)
    return torch.tensor(out, dtype=torch.float64).reshape(-1, T).T.contiguous()


def smooth_offsets(velocity: torch.Tensor, weight: torch.Tensor, fps: float, smooth: float,
                   *, tension: float = 0.0, ridge: float = 0.0) -> torch.Tensor:
    """The smooth per-frame offsets that cancel observed velocities where they are weighted.

    Minimises, for each of ``K`` independent channels, the discretised

        ``integral weight(t) (o'(t) + velocity(t))^2 dt + smooth^2 integral o''(t)^2 dt
        + tension integral o'(t)^2 dt + ridge integral o(t)^2 dt``

    over ``o (T, K)`` metres, with ``o'`` and ``velocity`` on the ``T - 1`` frame intervals: a
    pentadiagonal least-squares problem, solved in closed form (banded Cholesky, O(T)). Where
    ``weight`` is zero the offset is a cubic spline between the constrained stretches (with
    ``tension > 0`` its slope relaxes toward zero over about ``smooth / sqrt(tension)``
    seconds, so noise in short contacts does not run away across long gaps). With
    ``ridge = 0`` the free constant is set so that every channel has zero mean.

    Args:
        velocity: ``(T - 1, K)`` m/s, the velocity to cancel on each interval.
        weight: ``(T - 1,)`` >= 0, per-interval weight (e.g. the number of planted feet).
        fps: frames per second.
        smooth: seconds; the time scale of the second-difference penalty.
        tension: >= 0, dimensionless weight of the first-difference penalty (prior that the
            offset moves slowly), relative to one planted foot.
        ridge: 1 / s^2; pull toward zero offset (keeps an optional correction small).

    Returns:
        ``(T, K)`` float64 metres.
    """
    velocity = velocity.detach().to(torch.float64).cpu()
    weight = weight.detach().to(torch.float64).cpu()
    T, K = velocity.shape[0] + 1, velocity.shape[1]
    if T == 1:
        return torch.zeros(1, K, dtype=torch.float64)
    dt = 1.0 / fps
    w = (weight + tension) * fps  # (o_{t+1} - o_t)^2 fps^2 dt
    lam = smooth * smooth * fps ** 3  # (second difference * fps^2)^2 dt
    diag = torch.zeros(T, dtype=torch.float64)
    off1 = torch.zeros(T - 1, dtype=torch.float64)
    off2 = torch.zeros(max(T - 2, 0), dtype=torch.float64)
    # data and tension: first differences D1^T W D1
    diag[:-1] += w
    diag[1:] += w
    off1 -= w
    # smoothness: second differences lam * D2^T D2, rows (1, -2, 1) at (t, t + 1, t + 2)
    if T >= 3:
        m = T - 2
        for a, ca in enumerate((1.0, -2.0, 1.0)):
            diag[a:a + m] += lam * ca * ca
        for a, (ca, cb) in enumerate(((1.0, -2.0), (-2.0, 1.0))):
            off1[a:a + m] += lam * ca * cb
        off2 += lam
    # the constant (and, without data or tension, linear) null space: ridge, or a tiny one
    eps = ridge * dt if ridge > 0 else 1e-10 * max(float(diag.max()), 1.0)
    diag += eps
    # right-hand side -D1^T W g: the data residual is (o_{t+1} - o_t) + velocity dt
    g = (weight * fps)[:, None] * velocity * dt  # (T - 1, K)
    rhs = torch.zeros(T, K, dtype=torch.float64)
    rhs[:-1] += g
    rhs[1:] -= g
    out = _solve_banded_spd(diag.tolist(), off1.tolist(), off2.tolist(), rhs)
    if ridge <= 0:
        out = out - out.mean(0, keepdim=True)
    return out


def _planted_velocity(points: torch.Tensor, contacts: torch.Tensor, fps: float,
                      weights: torch.Tensor | None = None
                      ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Velocities of the planted feet on each frame interval.

    A foot counts on interval ``(t, t + 1)`` if it is in contact at both ends.

    Args:
        points: ``(T, 2 feet, 2 points, K)``.
        contacts: ``(T, 2)`` bool.
        weights: ``(T - 1, 2)`` robust weights of the feet, or ``None`` for ones.

    Returns:
        ``mean`` ``(T - 1, K)``: weighted mean velocity of the planted feet (m/s); ``total``
        ``(T - 1,)``: their summed weight; ``v`` ``(T - 1, 2, K)``: every foot's velocity.
    """
    w = (contacts[1:] & contacts[:-1]).to(torch.float64)  # (T - 1, 2)
    if weights is not None:
        w = w * weights
    v = (points[1:] - points[:-1]).mean(2) * fps  # (T - 1, 2, K) per-foot velocity
    total = w.sum(1)
    mean = (v * w[..., None]).sum(1) / total.clamp_min(1e-12)[:, None]
    return mean, total, v


def _robust_offsets(points: torch.Tensor, fixed: torch.Tensor, contacts: torch.Tensor, fps: float,
                    smooth: float, tension: float, ridge: float, outlier_speed: float | None,
                    iterations: int = 6) -> torch.Tensor:
    """``(T, K)`` offsets that still the planted ``points (T, 2, 2, K)``: :func:`smooth_offsets`,
    re-weighted (Cauchy weights ``1 / (1 + (r / outlier_speed)^2)`` of each foot's residual 3D
    speed ``r``, m/s: the corrected ``K`` components together with the uncorrected ``fixed``
    ones, ``(T, 2, 2, 3 - K)``) so that a foot wrongly marked as planted, or one that is still
    rolling over heel or toe, cannot drag the others."""
    T, K = points.shape[0], points.shape[-1]
    mean, total, v = _planted_velocity(points, contacts, fps)
    v_fixed = (fixed[1:] - fixed[:-1]).mean(2) * fps  # (T - 1, 2, 3 - K)
    if float(total.sum()) == 0:
        return torch.zeros(T, K, dtype=torch.float64)
    if outlier_speed is None:
        return smooth_offsets(mean, total, fps, smooth, tension=tension, ridge=ridge)
    offsets = torch.zeros(T, K, dtype=torch.float64)  # start from "no drift"
    for _ in range(iterations):
        rate = (offsets[1:] - offsets[:-1]) * fps  # (T - 1, K)
        r = torch.cat([v + rate[:, None, :], v_fixed], -1).norm(dim=-1)  # (T - 1, 2) residual speeds
        weights = 1.0 / (1.0 + (r / outlier_speed) ** 2)
        mean, total, _ = _planted_velocity(points, contacts, fps, weights)
        offsets = smooth_offsets(mean, total, fps, smooth, tension=tension, ridge=ridge)
    return offsets


def _depth_offset(j64: torch.Tensor, contacts: torch.Tensor, fps: float, smooth: float,
                  tension: float, outlier_speed: float | None) -> torch.Tensor:
    """Step 1 of :func:`remove_slip`: ``(T,)`` float64 metres added to camera z."""
    feet = j64[:, _FEET]
    return _robust_offsets(feet[..., 2:3], feet[..., :2], contacts, fps, smooth, tension, 0.0,
                           outlier_speed)[:, 0]


def remove_slip(joints3d, contacts, fps: float, up=LEVEL_UP, *, smooth: float = DEFAULT_SMOOTH,
                tension: float = DEFAULT_TENSION, outlier_speed: float | None = DEFAULT_OUTLIER_SPEED,
                fix_sliding: bool = False, slide_smooth: float = 0.3, slide_ridge: float = 1.0
                ) -> ContactResult:
    """Make planted feet stand still by smooth rigid translations (paper §4.1).

    Step 1 (always): a per-frame depth offset ``d (T,)`` added to the camera ``z`` of every
    joint, minimising the squared depth velocity of the planted ankle and toe points plus
    ``smooth^2`` times the integrated squared second derivative of ``d`` and ``tension`` times
    its integrated squared velocity (:func:`smooth_offsets`; a banded least-squares problem in
    closed form). Between contacts ``d`` is interpolated by that smooth spline; its mean is
    zero (the absolute depth is unobservable, and this one is left as it was). Feet whose depth
    velocity disagrees with the others' by much more than ``outlier_speed`` are down-weighted
    (iteratively re-weighted least squares), so a few wrong contacts do little harm. A
    translation along the optical axis is invisible under orthographic projection, so the
    ``x_c, y_c`` of the output are bit-for-bit those of the input.

    Step 2 (``fix_sliding=True``): the residual sliding of planted feet in the ground plane (the
    plane orthogonal to ``up``) is removed the same way, by a per-frame translation in that
    plane, with the stiffer ``slide_smooth`` and a pull toward zero ``slide_ridge`` that keeps
    it small. Trade-off: this moves the body in the image (it changes ``x_c`` and, for a pitched
    camera, ``y_c``), so the output no longer projects exactly onto the 2D points it was
    reconstructed from; it is off by default.

    Args:
        joints3d: ``(T, 20, 3)`` metres, camera frame.
        contacts: ``(T, 2)`` bool (left, right), e.g. from :func:`detect_contacts`.
        fps: frames per second, > 0.
        up: ``(3,)`` world vertical in camera coordinates.
        smooth: seconds, >= 0: time scale of the smoothness of the depth offset.
        tension: >= 0: prior weight against depth-offset velocity (relative to one planted
            foot); it keeps the offset from running away across long flight phases.
        outlier_speed: m/s, the scale of the robust weights; ``None`` for plain least squares.
        fix_sliding: also run step 2.
        slide_smooth: seconds, >= 0: smoothness of the ground-plane offset.
        slide_ridge: 1 / s^2, >= 0: how strongly the ground-plane offset is kept near zero.

    Returns:
        A :class:`ContactResult`.
    """
    j = _check_joints(joints3d)
    fps = _check_fps(fps)
    u = _check_up(up)
    T = j.shape[0]
    c = _check_contacts(contacts, T)
    smooth = _positive("smooth", smooth, allow_zero=True)
    tension = _positive("tension", tension, allow_zero=True)
    if outlier_speed is not None:
        outlier_speed = _positive("outlier_speed", outlier_speed)
    slide_smooth = _positive("slide_smooth", slide_smooth, allow_zero=True)
    slide_ridge = _positive("slide_ridge", slide_ridge, allow_zero=True)
    if smooth == 0 and tension == 0:
        raise MotionPriorError("smooth and tension cannot both be 0: frames without contact "
                               "would have no depth offset defined")
    j64 = j.detach().to(torch.float64).cpu()
    before = skating(j64, c, fps, u)

    # step 1: depth (camera z) offset
    depth = _depth_offset(j64, c, fps, smooth, tension, outlier_speed)
    out = j.detach().clone()
    out[..., 2] += depth.to(out)[:, None]  # x_c, y_c untouched, exactly

    # step 2: ground-plane offset
    slide = torch.zeros(T, 3, dtype=torch.float64)
    if fix_sliding:
        basis = _ground_basis(u)  # (2, 3)
        corrected = j64.clone()
        corrected[..., 2] += depth[:, None]
        feet = corrected[:, _FEET]
        ground = feet @ basis.T  # (T, 2, 2, 2) coordinates in the ground plane
        slide = _robust_offsets(ground, (feet @ u)[..., None], c, fps, slide_smooth, tension,
                                slide_ridge, outlier_speed) @ basis
        out = out + slide.to(out)[:, None, :]
    after = skating(out.to(torch.float64).cpu(), c, fps, u)
    return ContactResult(joints=out, contacts=c, depth_offset=depth.to(j.dtype),
                         slide_offset=slide.to(j.dtype), skating_before=before,
                         skating_after=after, up=u)
