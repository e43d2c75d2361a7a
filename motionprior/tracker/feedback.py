"""3D feedback: the snippet prior conditioned on the recent frames predicts the next one.

The recent ``n < L`` tracked frames and one empty frame form a snippet whose last frame is
missing; :func:`~motionprior.reconstruct` finds its MAP under the prior (a Gaussian
conditional within each component), and the missing frame's joints, rendered with the
snippet's camera, are the prediction. Their posterior std says how sure it is, and their
depths give the parts' depth order for the support maps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..reconstruct import reconstruct
from ..skeleton import NUM_JOINTS
from .body import PART_END, PART_START

# On 10 tracked frames, constant bones carry the tracker's own errors into the forecast (both
# arms toward the camera: a part lost at frame 31 instead of never), and the outlier screen
# takes fast limbs for outliers (JHMDB: PCK 48.7 -> 47.5 %); the tracker's confidence says more.
# 4 yaw starts: the same tracks within 0.04 px on the synthetic cases, 1.08x the tracker's speed.
_FORECAST = dict(ground_contact=False, num_yaw_starts=4, keep_hypotheses=2, em_iters=3, exact_iters=0,
             top_components=4, fix_bone_lengths=False, outlier_screen=0.0,
             # the tracker was benchmarked without these; the forecast frame is unseen anyway
             restore_detail=False, depth_smooth_s=0.0, exact_screen_dim=0)


@dataclass
class Forecast:
    """Attributes:
        points: ``(J, 2)`` predicted pixels of the next frame.
        sigma: ``(J,)`` their posterior std, pixels.
        part_depth: ``(Q,)`` predicted camera depth of every part, metres (smaller is nearer).
    """

    points: torch.Tensor
    sigma: torch.Tensor
    part_depth: torch.Tensor


def forecast(prior, points: np.ndarray, confidence: np.ndarray, min_confidence: float = 0.2,
             min_frames: int = 5) -> Forecast | None:
    """Predict the frame after ``points (n, J, 2)`` pixels with ``confidence (n, J)``.

    Returns ``None`` when too little is known: fewer than ``min_frames`` frames (from two or
    three frames the prediction is often worse than none), or too few confident points.

    Example:
        >>> import numpy as np                                               # doctest: +SKIP
        >>> f = forecast(prior, track.points[:10], track.confidence[:10])  # doctest: +SKIP
        >>> f.points.shape                                                   # doctest: +SKIP
        torch.Size([20, 2])
    """
    L = prior.layout.length
    n = min(len(points), L - 1)
    if n < max(2, min_frames):
        return None
    # the frames seen end the snippet and the predicted frame is its last: with fewer than L - 1
    # frames, missing ones go first, never between them and the prediction, so the predicted
    # frame is never the snippet's middle one, whose pelvis the canonical frame pins (its std
    # would then leave out where the body has moved to)
    pts = np.full((L, NUM_JOINTS, 2), np.nan)
    pts[L - 1 - n:L - 1] = points[-n:]
    conf = np.zeros((L, NUM_JOINTS))
    # a mask, not the lift's outlier priors: with those the JHMDB track got worse (median error
    # 7.6 -> 8.0 % of body height), see docs/evaluation-notes.md
    conf[L - 1 - n:L - 1] = (confidence[-n:] >= min_confidence).astype(float)
    if (conf > 0).sum() < 6:
        return None
    res = reconstruct(pts, prior, confidence=conf, **_FORECAST)
    s = float(res.scale[-1])
    nxt = res.joints3d[L - 1].double()
    depth = 0.5 * (nxt[PART_START, 2] + nxt[PART_END, 2])
    return Forecast(s * nxt[:, :2], s * res.joint_std[L - 1].double(), depth)
