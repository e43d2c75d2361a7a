"""Left/right label swaps in 2D detections, found and undone before the lift.

2D detectors label a limb "left" or "right" frame by frame, and in side views they swap the two
legs (or arms) for a few frames. Lifted as they are, those frames come out as a limb flipped in
depth. Per limb pair (arms, legs), a two-state Viterbi pass over the frames picks, for each
frame, the labelling as given or swapped that moves the least from frame to frame, with a
price on every swapped frame so that the labelling given stays the default:

    cost = sum_t move(t - 1, t) + price * [frame t swapped]

``move`` is the median distance of the limb's points between consecutive frames, in units of
the body's 2D size. A run of ``n`` swapped frames is undone where the two jumps it makes,
into and out of the run, add up to more than ``n * price`` body sizes.

Shapes: ``(T, J, 2)`` pixels, ``J = 20``.
"""

from __future__ import annotations

import numpy as np

from ..io.people import box_size, median_distance
from ..skeleton import JOINT_INDEX, LR_SWAP

#: The limb pairs decided apart: a detector often swaps the legs and not the arms.
LIMB_GROUPS: dict[str, tuple[str, ...]] = {
    "arms": ("l_shoulder", "l_elbow", "l_wrist", "l_hand", "r_shoulder", "r_elbow", "r_wrist", "r_hand"),
    "legs": ("l_hip", "l_knee", "l_ankle", "l_toe", "r_hip", "r_knee", "r_ankle", "r_toe"),
}


def _size(points: np.ndarray) -> float:
    """Median over frames of the larger side of the points' box, pixels."""
    sizes = [box_size(p) for p in points if np.isfinite(p).all(-1).sum() > 1]
    return float(np.median(sizes)) if sizes else 1.0


#: Points a limb pair needs in both frames for their move to count (fewer say too little).
MIN_SHARED = 3


def _moves(before: tuple[np.ndarray, np.ndarray], after: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """``(2, 2)`` median distance of the points ``(n, 2)`` from each labelling of one frame to
    each of the next; all 0 (no preference) where any pair shares fewer than
    :data:`MIN_SHARED` points, so that a gap never makes a change of labels free."""
    out = np.array([[median_distance(before[a], after[b], MIN_SHARED) for b in (0, 1)] for a in (0, 1)])
    return out if np.isfinite(out).all() else np.zeros((2, 2))


def find_swaps(points, price: float = 0.02) -> dict[str, np.ndarray]:
    """Frames whose left and right labels are swapped, per limb pair.

    Args:
        points: ``(T, J, 2)`` pixels, NaN for missing points.
        price: what a swapped frame costs, in body sizes of movement (the larger side of the
            2D box, median over frames): a swap is chosen only where it saves more.

    Returns:
        ``{"arms": (T,) bool, "legs": (T,) bool}``: frames to swap back.

    Example:
        >>> import numpy as np
        >>> from motionprior import JOINT_NAMES
        >>> pts = np.zeros((6, 20, 2)); pts[..., 1] = np.arange(20) * 10.0   # a 190 px tall figure
        >>> for j, n in enumerate(JOINT_NAMES):
        ...     pts[:, j, 0] = -20 if n.startswith("l_") else 20 if n.startswith("r_") else 0
        >>> legs = [JOINT_NAMES.index(n) for n in LIMB_GROUPS["legs"]]
        >>> pts[3][legs] = pts[3][[LR_SWAP[j] for j in legs]]             # frame 3: the legs swapped
        >>> find_swaps(pts)["legs"].nonzero()[0].tolist(), bool(find_swaps(pts)["arms"].any())
        ([3], False)
    """
    p = np.asarray(points, dtype=np.float64)
    T = len(p)
    size = _size(p)
    swapped = p[:, list(LR_SWAP)]
    out = {}
    for name, joints in LIMB_GROUPS.items():
        idx = [JOINT_INDEX[n] for n in joints]
        given, other = p[:, idx], swapped[:, idx]
        cost = np.array([0.0, price])
        back = np.zeros((T, 2), dtype=int)
        for t in range(1, T):
            move = _moves((given[t - 1], other[t - 1]), (given[t], other[t])) / size
            total = cost[:, None] + move                  # [from, to]
            back[t] = total.argmin(0)
            cost = total.min(0) + np.array([0.0, price])
        state = np.zeros(T, dtype=int)
        state[-1] = int(cost.argmin())
        for t in range(T - 1, 0, -1):
            state[t - 1] = back[t, state[t]]
        out[name] = state.astype(bool)
    return out


def relabel(values, swaps: dict[str, np.ndarray]) -> np.ndarray:
    """``values (T, J, ...)`` (points, confidences) with left and right exchanged in the frames
    ``swaps`` marks (:func:`find_swaps`), per limb pair."""
    out = np.array(values, dtype=np.float64)
    for name, frames in swaps.items():
        if frames.any():
            idx = [JOINT_INDEX[n] for n in LIMB_GROUPS[name]]
            out[np.ix_(frames, idx)] = out[np.ix_(frames, [LR_SWAP[j] for j in idx])]
    return out


def undo_swaps(points, confidence=None, min_confidence: float = 0.0, price: float = 0.02):
    """``points`` (and ``confidence``) with the frames of :func:`find_swaps` relabelled, the
    swaps found on the points of at least ``min_confidence`` (all, without ``confidence``).

    Returns:
        ``(points (T, J, 2), confidence (T, J) or None, swaps)``, ``swaps`` as
        :func:`find_swaps` returns it.
    """
    p = np.asarray(points, dtype=np.float64)
    seen = p if confidence is None else np.where((np.asarray(confidence) >= min_confidence)[..., None], p, np.nan)
    swaps = find_swaps(seen, price)
    return relabel(p, swaps), None if confidence is None else relabel(confidence, swaps), swaps
