"""Drawing a 2D track over video frames (OpenCV): patch outlines, points, confidence."""

from __future__ import annotations

import numpy as np

from ..skeleton import BONES, JOINT_NAMES

_LEFT, _RIGHT, _MID = (60, 160, 255), (255, 120, 40), (80, 230, 80)


def _colour(name: str):
    return _LEFT if name.startswith("l_") else _RIGHT if name.startswith("r_") else _MID


def draw_track_frame(frame: np.ndarray, points: np.ndarray, confidence: np.ndarray | None = None,
                     polygons: np.ndarray | None = None, truth: np.ndarray | None = None,
                     label: str | None = None) -> np.ndarray:
    """One overlay frame.

    Args:
        frame: ``(H, W, 3)`` uint8 RGB.
        points: ``(J, 2)`` pixels; confidence: ``(J,)`` in [0, 1] (dim points are unsure).
        polygons: ``(Q, 4, 2)`` patch corners, pixels; truth: ``(J, 2)`` true points (white).
        label: text in the corner.

    Returns:
        ``(H, W, 3)`` uint8 RGB (left side blue, right side orange, as seen by the person).

    Example:
        >>> import numpy as np
        >>> out = draw_track_frame(np.zeros((60, 80, 3), np.uint8), np.full((20, 2), 30.0))
        >>> out.shape, out.dtype
        ((60, 80, 3), dtype('uint8'))
    """
    import cv2

    img = np.ascontiguousarray(frame.copy())
    if polygons is not None:
        from ..body_parts import PART_NAMES
        for name, poly in zip(PART_NAMES, polygons):
            cv2.polylines(img, [np.round(poly).astype(np.int32)], True, _colour(name), 1, cv2.LINE_AA)
    ok = np.isfinite(points).all(-1)
    for c, p in BONES:
        if ok[c] and ok[p]:
            cv2.line(img, tuple(np.round(points[p]).astype(int)), tuple(np.round(points[c]).astype(int)),
                     _colour(JOINT_NAMES[c]), 2, cv2.LINE_AA)
    for j, name in enumerate(JOINT_NAMES):
        if not ok[j]:
            continue
        conf = 1.0 if confidence is None else float(confidence[j])
        col = tuple(int(v * (0.3 + 0.7 * conf)) for v in _colour(name))
        cv2.circle(img, tuple(np.round(points[j]).astype(int)), 3, col, -1, cv2.LINE_AA)
    if truth is not None:
        for q in truth[np.isfinite(truth).all(-1)]:
            cv2.circle(img, tuple(np.round(q).astype(int)), 2, (255, 255, 255), 1, cv2.LINE_AA)
    if label:
        cv2.putText(img, label, (5, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return img


def draw_track(frames: np.ndarray, track, truth: np.ndarray | None = None) -> np.ndarray:
    """Overlay a :class:`~motionprior.tracker.Track` on its frames: ``(T, H, W, 3)`` uint8 RGB
    (the tracked frames only; ``truth`` ``(T, J, 2)`` optional)."""
    polys = track.polygons()
    return np.stack([
        draw_track_frame(frames[f], track.points[i], track.confidence[i], polys[i],
                         None if truth is None else truth[i], f"frame {f}")
        for i, f in enumerate(track.frames)])
