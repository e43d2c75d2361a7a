"""Dense optical flow as a prediction of where the arms move (beyond the paper; off by default).

The patch fit is local: an arm that moves further between two frames than its coarsest level
can see is not followed. OpenCV's DIS flow (Kroeger et al. 2016) from the previous frame to the
current one, fitted inside each part's patch by a similarity and weighted by the part's support
map, predicts where its points go; pixels whose forward and backward flow disagree (occlusion
boundaries) are left out. The prediction is one more robust
:class:`~motionprior.tracker.fit.Prediction`, so the image term still places the patches.
Cardboard People (Ju et al. 1996) fitted each patch's motion to the image directly; here the
flow only proposes.

Shapes: ``Q = 14`` parts, ``(h, w)`` template pixels, ``J = 20`` points, ``N = h w``.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np
import torch

from ..skeleton import JOINT_NAMES
from .appearance import template_grid
from .body import BodyConstants, part_affines
from .config import TrackerConfig
from .fit import FrameFit, Prediction


_MARGIN = 0.25  # of the body height around the body's points
_WORK_HEIGHT_PX = 160.0  # frames are shrunk so the body is about this tall (DIS's pyramid takes the motion)


def _gray(frame: np.ndarray, scale: float) -> np.ndarray:
    g = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
    if scale < 1.0:
        g = cv2.resize(g, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    return g


def _sample(flow: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """``(N, 2)`` bilinear samples of ``flow (H, W, 2)`` at pixels ``xy (N, 2)`` (clamped)."""
    H, W = flow.shape[:2]
    x = np.clip(xy[:, 0], 0, W - 1.001)
    y = np.clip(xy[:, 1], 0, H - 1.001)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    return ((1 - fx) * (1 - fy) * flow[y0, x0] + fx * (1 - fy) * flow[y0, x0 + 1]
            + (1 - fx) * fy * flow[y0 + 1, x0] + fx * fy * flow[y0 + 1, x0 + 1])


def part_motion_points(flows, scale: float, affines: torch.Tensor, support: torch.Tensor, points: np.ndarray,
                       joint_parts: list[list[int]], max_error_px: float, min_support: float = 20.0) -> np.ndarray:
    """Where ``points`` move under each part's motion, fitted to the flow inside its patch.

    A point at a limb's end sees half background; the pixels inside the patch, weighted by
    their support, see the limb. Each part's flow is fitted by a similarity (rotation, scale,
    translation; an affine map is ill-posed across a thin limb), and every point moves by the
    parts that touch it, weighted by their support.

    Args:
        flows: ``(fwd, bwd)`` ``(H', W', 2)`` flows of the frames shrunk by ``scale``.
        affines: ``(Q, 2, 3)`` template-to-image maps of the previous frame (full resolution).
        support: ``(Q, h, w)`` the parts' visibility there.
        points: ``(J, 2)`` pixels in the previous frame.
        joint_parts: per point, the parts that move it.
        max_error_px: pixels whose forward-backward error exceeds this count for nothing.
        min_support: a part with fewer visible template pixels than this predicts nothing.

    Returns:
        ``(J, 2)`` pixels in the current frame; NaN where no part predicts the point.

    Example:
        >>> import numpy as np, torch
        >>> fwd = np.tile(np.float32([3.0, -2.0]), (60, 80, 1))               # all moves (3, -2) px
        >>> A = torch.tensor([[[1.0, 0.0, 20.0], [0.0, 1.0, 30.0]]])          # one 20 x 10 px patch
        >>> pts = np.array([[20.0, 35.0], [39.0, 35.0]])                       # its two ends
        >>> part_motion_points((fwd, -fwd), 1.0, A, torch.ones(1, 10, 20), pts, [[0], [0]], 1.0)
        array([[23., 33.],
               [42., 33.]])
    """
    fwd, bwd = flows
    Q, h, w = support.shape
    g = template_grid((h, w), torch.float64)
    xy = torch.einsum("qij,hwj->qhwi", affines.double(), g).reshape(-1, 2).numpy()
    xs = (xy + 0.5) * scale - 0.5                                          # pixel centres in the shrunk frames
    f = _sample(fwd, xs)
    err = np.linalg.norm(f + _sample(bwd, xs + f), axis=-1) / scale
    Hf, Wf = fwd.shape[:2]
    inside = (xs[:, 0] >= 0) & (xs[:, 0] <= Wf - 1) & (xs[:, 1] >= 0) & (xs[:, 1] <= Hf - 1)
    wt = support.double().reshape(-1).numpy() * (err <= max_error_px) * inside
    x, y = xy.reshape(Q, -1, 2), (xy + f / scale).reshape(Q, -1, 2)
    wt = wt.reshape(Q, -1)
    mass = wt.sum(1)
    m = wt / np.maximum(mass, 1e-9)[:, None]                               # (Q, N)
    cx, cy = np.einsum("qn,qnk->qk", m, x), np.einsum("qn,qnk->qk", m, y)
    dx, dy = x - cx[:, None], y - cy[:, None]
    den = np.maximum(np.einsum("qn,qnk->q", m, dx * dx), 1e-9)
    a = np.einsum("qn,qnk->q", m, dx * dy) / den                          # s cos
    b = np.einsum("qn,qn->q", m, dx[..., 0] * dy[..., 1] - dx[..., 1] * dy[..., 0]) / den  # s sin
    d = points[None] - cx[:, None]                                         # (Q, J, 2)
    moved = cy[:, None] + np.stack([a[:, None] * d[..., 0] - b[:, None] * d[..., 1],
                                    b[:, None] * d[..., 0] + a[:, None] * d[..., 1]], -1)
    use = np.zeros((len(points), Q))
    for j, parts in enumerate(joint_parts):
        use[j, parts] = 1.0
    use *= np.where(mass >= min_support, mass, 0.0)
    total = use.sum(1, keepdims=True)
    return np.einsum("jq,qjk->jk", use, moved) / np.where(total > 0, total, np.nan)


@functools.lru_cache(maxsize=2)
def _flow_joints(legs: bool) -> np.ndarray:
    """``(J,)`` the points the flow predicts: the arms' elbows, wrists and hands (and with
    ``legs`` the knees, ankles and toes)."""
    ends = ("elbow", "wrist", "hand") + (("knee", "ankle", "toe") if legs else ())
    return np.array([n.split("_", 1)[-1] in ends for n in JOINT_NAMES])


def flow_prediction(prev: np.ndarray, cur: np.ndarray, fit: FrameFit, const: BodyConstants,
                    joint_parts: list[list[int]], body_height_px: float, cfg: TrackerConfig) -> Prediction | None:
    """The pull of the arms' points (with ``cfg.flow_legs`` the legs' too) toward where the flow
    inside their parts moves them (:func:`part_motion_points`).

    Args:
        prev, cur: ``(H, W, 3)`` uint8 RGB frames, the previous and the current one.
        fit: the previous frame's :class:`~motionprior.tracker.fit.FrameFit`.
        const: the body constants; joint_parts: per point, the parts that move it.
        body_height_px: the person's height; the flow runs on a crop around the body, shrunk
            so that it is about 160 px tall.
        cfg: ``flow_weight`` (0: returns ``None``), ``flow_sigma`` (px), ``flow_robust``,
            ``flow_max_error`` (share of the body height) and ``flow_legs``.

    Returns:
        a :class:`~motionprior.tracker.fit.Prediction` (NaN for the points it does not
        predict), or ``None`` when it is off or no part has support.
    """
    if cfg.flow_weight <= 0:
        return None
    s = min(1.0, _WORK_HEIGHT_PX / max(body_height_px, 1.0))
    pts = fit.points.double().numpy()
    joints = _flow_joints(cfg.flow_legs)
    H, W = cur.shape[:2]
    m = _MARGIN * body_height_px  # the flow of a crop around the body: the rest costs time
    x0, y0 = (max(0, int(np.floor(v - m))) for v in pts.min(0))
    x1, y1 = min(W, int(np.ceil(pts[:, 0].max() + m)) + 1), min(H, int(np.ceil(pts[:, 1].max() + m)) + 1)
    if x1 - x0 < 16 or y1 - y0 < 16:
        return None
    g0, g1 = _gray(prev[y0:y1, x0:x1], s), _gray(cur[y0:y1, x0:x1], s)
    dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_MEDIUM)
    flows = dis.calc(g0, g1, None), dis.calc(g1, g0, None)
    origin = np.array([x0, y0], dtype=np.float64)
    A = part_affines(fit.params, const, cfg.template_size).clone()
    A[:, :, 2] -= torch.as_tensor(origin, dtype=A.dtype)
    q = part_motion_points(flows, s, A, fit.support[0], pts - origin, joint_parts,
                           cfg.flow_max_error * body_height_px) + origin
    q[~joints] = np.nan
    if not np.isfinite(q).any():
        return None
    pts = torch.as_tensor(q, dtype=torch.float32)
    sigma = torch.full((len(q),), cfg.flow_sigma, dtype=torch.float32)
    return Prediction(pts, sigma, cfg.flow_weight, cfg.flow_robust or None)
