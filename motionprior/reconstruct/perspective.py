"""The sequence stage of a pinhole lift: windows solved in their virtual views, put in the
camera frame with absolute depth, brought to one body size, stitched, and expressed in a world
frame with the ground at ``y = 0``.

Depth from one view: a window's scale ``s`` (pixels per metre at its depth) gives its depth
``t_z = f / s`` for the size of its snippet. A body ``k`` times larger ``k`` times further
away has the same image, so the sequence's size is a choice: by default the median of the
windows' MAP snippets (the prior's body-size distribution, given the image), or the user's
``subject_height``. Every window is scaled about the camera centre to that size, which leaves
its image exactly as it was.

The post-processing steps of the orthographic path act along the rays here, so that the image
stays fitted: depth smoothing and the ground-contact slip removal scale points about the
camera centre instead of shifting their depth.

Frames: ``joints3d`` in the camera frame (metres, x right, y down, z > 0 away from the lens);
the world frame of :class:`~motionprior.camera.FittedCamera` (Y up, ground at 0).
"""

from __future__ import annotations

import math

import torch

from ..camera.models import FittedCamera, PinholeCamera
from ..camera.orthographic import tilt_matrix, world_to_camera
from ..camera.pinhole import WindowViews, perspective_project
from ..skeleton import BONES, JOINT_INDEX
from .config import ReconstructConfig

#: The lens is never put closer than this to a joint (metres): no output point is behind it.
MIN_DEPTH = 0.05
#: The top of the head above the ``head`` point (metres), for :func:`standing_height`.
HEAD_TOP = 0.2
#: Ankle height above the ground of a standing person (metres), for :func:`standing_height`.
ANKLE_HEIGHT = 0.08
_CHAIN = tuple((JOINT_INDEX[c], JOINT_INDEX[p]) for c, p in (
    ("l_knee", "l_ankle"), ("l_hip", "l_knee"), ("r_knee", "r_ankle"), ("r_hip", "r_knee"),
    ("chest", "pelvis"), ("neck", "chest"), ("head", "neck")))
_BONES = torch.tensor(BONES)


def body_size(joints: torch.Tensor) -> torch.Tensor:
    """``(...)`` metres: the summed length of the skeleton's 19 bones of ``joints (..., L, J, 3)``,
    averaged over the ``L`` frames. One number that scales with the body, for bringing windows
    to one size: the image fits a window's whole body, and the whole skeleton's length follows
    the size its scale was fitted for more closely than the limbs' alone do (windows brought
    to one limb length jittered in depth: docs/evaluation-notes.md).
    """
    c, p = _BONES.T
    return (joints[..., c, :] - joints[..., p, :]).norm(dim=-1).sum(-1).mean(-1)


def standing_height(joints: torch.Tensor) -> float:
    """The standing height (metres) of a body moving as ``joints (T, J, 3)``: the median lengths
    of the shins, thighs (averaged over both sides) and of the spine and neck, plus the ankle's
    height (:data:`ANKLE_HEIGHT`) and the head's top above its point (:data:`HEAD_TOP`).

    Example:
        >>> import numpy as np, torch
        >>> from motionprior.synth import generate_motion
        >>> m = generate_motion("walk", num_frames=30, rng=np.random.default_rng(0))
        >>> 1.4 < standing_height(torch.as_tensor(m.joints)) < 2.0
        True
    """
    x = torch.as_tensor(joints, dtype=torch.float64)
    lengths = [float((x[:, c] - x[:, p]).norm(dim=-1).median()) for c, p in _CHAIN]
    legs = 0.5 * (lengths[0] + lengths[1] + lengths[2] + lengths[3])
    return legs + sum(lengths[4:]) + ANKLE_HEIGHT + HEAD_TOP


def height_scale(joints: torch.Tensor, height: float) -> float:
    """The factor that gives ``joints (T, J, 3)``, scaled by it, a :func:`standing_height` of
    ``height`` metres (the ankle's and the head top's allowances stay as they are)."""
    fixed = ANKLE_HEIGHT + HEAD_TOP
    return (height - fixed) / (standing_height(joints) - fixed)


def _origins(snip: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor,
             views: WindowViews) -> tuple[torch.Tensor, torch.Tensor]:
    """``(R (N, ..., 3, 3), t (N, ..., 3))``: the world -> view rotation of every snippet
    ``(N, ..., L, J, 3)`` and the view-frame position of its canonical origin: its centroid at
    depth ``f / s`` on the ray of ``v / s`` (:mod:`~motionprior.camera.pinhole`)."""
    extra = snip.dim() - 4                      # hypothesis dimensions after N
    tilt = views.tilt.reshape(views.tilt.shape[0], *([1] * extra), 3, 3)
    R = world_to_camera(theta, tilt=tilt)                                  # (N, ..., 3, 3)
    centroid_z = torch.einsum("...k,...ljk->...lj", R[..., 2, :], snip).mean((-1, -2))
    t = torch.cat([offset / scale[..., None], (views.focal / scale - centroid_z)[..., None]], -1)
    return R, t


def window_points(snip: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor,
                  views: WindowViews) -> torch.Tensor:
    """Snippets ``(N, ..., L, J, 3)`` (world canonical frame) at their view cameras ``theta, scale
    (N, ...)``, ``offset (N, ..., 2)`` -> the camera frame with absolute depth, metres: placed in
    their views by :func:`_origins`, rotated back by ``V^T``."""
    extra = snip.dim() - 4
    R, t = _origins(snip, theta, scale, offset, views)
    cam = torch.einsum("...ik,...ljk->...lji", R, snip) + t[..., None, None, :]
    V = views.rotation.reshape(views.rotation.shape[0], *([1] * extra), 3, 3)
    return torch.einsum("...ki,...ljk->...lji", V, cam)                    # V^T x


def floor_heights(snip: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor,
                  views: WindowViews, up: torch.Tensor) -> torch.Tensor:
    """``(N,)`` metres: the lens's height above each window's ground (the snippet's ``y = 0``,
    the prior's floor) along the world's ``up (3,)`` in camera coordinates, for the windows'
    snippets ``(N, L, J, 3)`` at their cameras."""
    _, t = _origins(snip, theta, scale, offset, views)
    X0 = (views.rotation.transpose(-1, -2) @ t[..., None])[..., 0]          # the origin, camera frame
    return -(X0 @ up)


def along_rays(joints: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
    """``joints (..., 3)`` moved along their rays to ``depth (...)``: the image is unchanged."""
    z = joints[..., 2]
    return joints * (depth / z).unsqueeze(-1)


def keep_in_front(joints: torch.Tensor) -> torch.Tensor:
    """Joints at least :data:`MIN_DEPTH` in front of the lens (moved along their rays, or in
    depth alone where a joint is not in front at all)."""
    z = joints[..., 2]
    if bool((z >= MIN_DEPTH).all()):
        return joints
    fixed = torch.where((z > 0)[..., None], along_rays(joints, z.clamp_min(MIN_DEPTH)),
                        torch.cat([joints[..., :2], torch.full_like(z, MIN_DEPTH)[..., None]], -1))
    return torch.where((z >= MIN_DEPTH)[..., None], joints, fixed)


def reprojection_px(joints: torch.Tensor, points: torch.Tensor, focal: float, center) -> torch.Tensor:
    """``(T, J)`` pixels between ``points (T, J, 2)`` and ``joints (T, J, 3)`` seen by the camera
    (NaN where a point is missing)."""
    return (perspective_project(joints.to(torch.float64), focal, center) - points.to(torch.float64)).norm(dim=-1)


def camera_tilt(pitch: float, roll: float) -> torch.Tensor:
    """``(3, 3)`` float64 tilt of a camera (world -> camera without yaw, before ``C``)."""
    return tilt_matrix(pitch, roll, dtype=torch.float64)


def world_up(pitch: float, roll: float) -> torch.Tensor:
    """``(3,)`` float64: the world's up direction in the camera frame."""
    return world_to_camera(torch.zeros((), dtype=torch.float64), pitch, roll)[:, 1]


def fitted_camera(camera: PinholeCamera, focal: float, pitch: float, roll: float, height: float,
                  estimated: tuple[str, ...]) -> FittedCamera:
    """The :class:`~motionprior.camera.FittedCamera` of a pinhole lift."""
    return FittedCamera("pinhole", float(pitch), float(roll), float(focal), tuple(camera.center),
                        tuple(camera.image_size), float(height), estimated, camera.focal_guess)


def check_subject_height(subject_height) -> float | None:
    """``subject_height`` as metres, or a clear error outside 0.5-2.5 m."""
    from ..errors import MotionPriorError

    if subject_height is None:
        return None
    if isinstance(subject_height, bool) or not isinstance(subject_height, (int, float)) \
            or not math.isfinite(float(subject_height)) or not 0.5 <= float(subject_height) <= 2.5:
        raise MotionPriorError(f"subject_height must be a standing height in metres within 0.5-2.5; "
                               f"got {subject_height!r}")
    return float(subject_height)


def check_camera_config(cfg: ReconstructConfig, camera: PinholeCamera) -> None:
    """A known tilt is the camera's to give: refuse a config tilt beside a pinhole camera."""
    from ..errors import MotionPriorError

    if cfg.pitch != 0.0 or cfg.roll != 0.0:
        raise MotionPriorError("with a PinholeCamera, give a known tilt as PinholeCamera(pitch=..., roll=...); "
                               f"the config's pitch={cfg.pitch!r}, roll={cfg.roll!r} are the orthographic camera's")


__all__ = ["ANKLE_HEIGHT", "HEAD_TOP", "MIN_DEPTH", "along_rays", "body_size", "camera_tilt", "check_camera_config",
           "check_subject_height", "fitted_camera", "floor_heights", "height_scale", "keep_in_front", "reprojection_px",
           "standing_height", "window_points", "world_up"]
