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


def snippet_slots(num_frames: int, length: int, fps: float, prior_fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Where the last ``num_frames`` frames of a video at ``fps`` go in a snippet of ``length``
    frames at ``prior_fps`` whose last frame is the next video frame: ``(slots, back)``, the
    snippet frames filled and, for each, how many frames back from the newest (1 = newest) its
    video frame is. Each video frame goes to the nearest slot of its time, and each slot takes
    the nearest frame; slots without one stay missing.

    Example:
        >>> snippet_slots(10, 11, 60.0, 30.0)                  # 60 fps: every other frame
        (array([5, 6, 7, 8, 9]), array([10,  8,  6,  4,  2]))
        >>> snippet_slots(10, 11, 15.0, 30.0)[0]               # 15 fps: every other slot
        array([0, 2, 4, 6, 8])
    """
    ratio = prior_fps / fps                                            # slots per video frame
    if ratio < 1:  # faster video: the nearest frame for each slot
        back = np.rint((length - 1 - np.arange(length - 1)) / ratio).astype(int)
        slots = np.arange(length - 1)
        ok = (back >= 1) & (back <= num_frames)
        return slots[ok], back[ok]
    back = np.arange(1, num_frames + 1)
    slots = length - 1 - np.rint(back * ratio).astype(int)
    ok = slots >= 0
    return slots[ok][::-1], back[ok][::-1]


def forecast(prior, points: np.ndarray, confidence: np.ndarray, min_confidence: float = 0.2,
             min_frames: int = 5, fps: float | None = None) -> Forecast | None:
    """Predict the frame after ``points (n, J, 2)`` pixels with ``confidence (n, J)``.

    Returns ``None`` when too little is known: fewer than ``min_frames`` frames (from two or
    three frames the prediction is often worse than none), or too few confident points. The
    frames, at ``fps`` (the prior's rate when ``None``), are placed at their times in a snippet
    of the prior's rate (:func:`snippet_slots`), and ``min_frames`` counts frames of the prior's
    rate.

    Example:
        >>> import numpy as np                                               # doctest: +SKIP
        >>> f = forecast(prior, track.points[:10], track.confidence[:10])  # doctest: +SKIP
        >>> f.points.shape                                                   # doctest: +SKIP
        torch.Size([20, 2])
    """
    fcs = forecasts(prior, points, confidence, 1, min_confidence, min_frames, fps)
    return None if fcs is None else fcs[0]


def forecasts(prior, points: np.ndarray, confidence: np.ndarray, count: int, min_confidence: float = 0.2,
              min_frames: int = 5, fps: float | None = None) -> list[Forecast] | None:
    """:func:`forecast` of the ``count`` frames after ``points (n, J, 2)``, from one
    reconstruction: the snippet ends with the ``count`` unseen frames (at their times at the
    prior's rate), so the frames seen fill fewer of its slots.

    Returns:
        one :class:`Forecast` per frame ahead (the next one first), or ``None`` as for
        :func:`forecast`.
    """
    L = prior.layout.length
    prior_fps = float(prior.layout.fps)
    fps = prior_fps if fps is None else float(fps)
    ratio = prior_fps / fps
    back = np.rint((count - 1 - np.arange(count)) * ratio).astype(int)   # slots before the last
    length = L - int(back[0])                                             # the snippet up to the next frame
    # the frames seen end the snippet and the predicted frames are its last: with fewer than
    # L - 1 frames, missing ones go first, never between them and the predictions, so a
    # predicted frame is never the snippet's middle one, whose pelvis the canonical frame pins
    # (its std would then leave out where the body has moved to)
    if length < 3 or min(len(points) * ratio, length - 1) < max(2, min_frames):
        return None
    slots, seen_back = snippet_slots(len(points), length, fps, prior_fps)
    if len(slots) < 2:
        return None
    pts = np.full((L, NUM_JOINTS, 2), np.nan)
    pts[slots] = points[len(points) - seen_back]
    conf = np.zeros((L, NUM_JOINTS))
    # a mask, not the lift's outlier priors: with those the JHMDB track got worse (median error
    # 7.6 -> 8.0 % of body height), see docs/evaluation-notes.md
    conf[slots] = (confidence[len(confidence) - seen_back] >= min_confidence).astype(float)
    if (conf > 0).sum() < 6:
        return None
    res = reconstruct(pts, prior, confidence=conf, **_FORECAST)
    s = float(res.scale[-1])
    out = []
    for k in L - 1 - back:
        nxt = res.joints3d[k].double()
        depth = 0.5 * (nxt[PART_START, 2] + nxt[PART_END, 2])
        out.append(Forecast(s * nxt[:, :2], s * res.joint_std[k].double(), depth))
    return out
