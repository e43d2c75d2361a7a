"""Following people through a keypoint file that holds several per frame.

``people[t]`` is the list of ``(keypoints (L, 3) [u_px, v_px, confidence], score[, track id])``
detected in frame ``t`` (NaN rows: keypoints not found; the track id where the detector tracked
people itself, else ``None``). A person is matched from frame to frame by the
median pixel distance of their shared keypoints, within a gate: a quarter of their size (the
larger side of their keypoints' box) one frame later, a twentieth more for every further frame
since they were last seen, at most their whole size. Beyond it, the person is not in the frame.
"""

from __future__ import annotations

import numpy as np

from ..errors import MotionPriorError

#: Frames a person may go unseen before a later detection counts as someone new.
FORGET_AFTER = 30


def median_distance(a: np.ndarray, b: np.ndarray, min_shared: int = 1) -> float:
    """Median pixel distance between the points ``(L, 2 | 3)`` (``u, v`` first; rows with a
    NaN are not found) found in both; ``inf`` where fewer than ``min_shared`` are."""
    both = np.isfinite(a).all(1) & np.isfinite(b).all(1)
    if both.sum() < max(1, min_shared):
        return np.inf
    return float(np.median(np.linalg.norm(a[both, :2] - b[both, :2], axis=1)))


def box_size(kp: np.ndarray) -> float:
    """The larger side of the box around the points ``(L, 2 | 3)`` found, pixels (0 for fewer
    than two)."""
    ok = np.isfinite(kp).all(1)
    return float(np.ptp(kp[ok, :2], axis=0).max()) if ok.sum() > 1 else 0.0


def _gate(last: np.ndarray, since: int) -> float:
    """How far (pixels) a person last seen ``since`` frames ago as ``last`` may have moved."""
    return min(1.0, 0.2 + 0.05 * since) * max(box_size(last), 1.0)


def follow_person(people: list, last: np.ndarray | None = None) -> list[np.ndarray | None]:
    """One person per frame: the person nearest the last one chosen (at the start ``last``, or
    else the first frame's best score), where within the gate; ``None`` where not.

    Example:
        >>> kp = lambda x: np.array([[x, 0.0, 1.0], [x, 100.0, 1.0]])
        >>> frames = [[(kp(0.0), 0.9), (kp(500.0), 0.5)], [(kp(505.0), 0.9), (kp(3.0), 0.4)], [(kp(600.0), 1.0)]]
        >>> [None if p is None else float(p[0, 0]) for p in follow_person(frames)]
        [0.0, 3.0, None]
    """
    chosen, since = [], 0
    for cands in people:
        since += 1
        pick = None
        if cands and last is None:
            pick = max(cands, key=lambda c: c[1])[0]
        elif cands:
            near = min(cands, key=lambda c: median_distance(c[0], last))[0]
            if median_distance(near, last) <= _gate(last, since):
                pick = near
        if pick is not None:
            last, since = pick, 0
        chosen.append(pick)
    return chosen


def check_box(box, where: str) -> tuple[float, float, float, float]:
    """``(x0, y0, x1, y1)`` pixels as floats, or a clear error."""
    try:
        b = tuple(float(v) for v in box)
    except (TypeError, ValueError):
        b = ()
    if len(b) != 4 or not all(np.isfinite(b)) or b[2] <= b[0] or b[3] <= b[1]:
        raise MotionPriorError(f"{where}: box must be (x0, y0, x1, y1) pixels with x1 > x0 and y1 > y0; got {box!r}")
    return b


def box_start(people: list, frame: int, box, where: str) -> np.ndarray:
    """The person of frame ``frame`` with the most keypoints inside ``box`` ``(x0, y0, x1, y1)``
    pixels (ties: the best score): their keypoint array, one of ``people``'s."""
    if not 0 <= frame < len(people):
        raise MotionPriorError(f"{where}: frame {frame} is outside the keypoints' {len(people)} frames")
    x0, y0, x1, y1 = check_box(box, where)

    def inside(kp):
        ok = np.isfinite(kp).all(1)
        return int((ok & (kp[:, 0] >= x0) & (kp[:, 0] <= x1) & (kp[:, 1] >= y0) & (kp[:, 1] <= y1)).sum())

    cands = [c for c in people[frame] if inside(c[0]) > 0]
    if not cands:
        raise MotionPriorError(f"{where}: no person of frame {frame} has a keypoint inside the box {list(box)}")
    return max(cands, key=lambda c: (inside(c[0]), c[1]))[0]


def first_start(people: list) -> np.ndarray | None:
    """The person :func:`follow_person` starts from by default: the first frame with anyone's
    most confident (``None`` for a file with nobody)."""
    return next((max(cands, key=lambda c: c[1])[0] for cands in people if cands), None)


def follow_from_box(people: list, frame: int, box, where: str) -> list[np.ndarray | None]:
    """:func:`follow_person` from :func:`box_start`, forward and backward from frame ``frame``."""
    start = box_start(people, frame, box, where)
    before = follow_person(people[:frame][::-1], start)[::-1]
    return before + [start] + follow_person(people[frame + 1:], start)


def person_tracks(people: list, min_frames: int = 1) -> list[list[np.ndarray | None]]:
    """Every person through the frames: ``tracks[k][t]`` is person ``k``'s keypoints in frame
    ``t`` or ``None``. Each frame's detections are matched to the people seen before, nearest
    pairs first, within each person's gate; a detection left over is someone new. A person
    unseen for :data:`FORGET_AFTER` frames is not matched again.

    Returns:
        the tracks seen in at least ``min_frames`` frames, the most frames first (ties: the
        earliest first).

    Example:
        >>> kp = lambda x: np.array([[x, 0.0, 1.0], [x, 100.0, 1.0]])
        >>> frames = [[(kp(0.0), 0.9)], [(kp(500.0), 0.5), (kp(2.0), 0.9)], [(kp(4.0), 0.9), (kp(503.0), 0.9)]]
        >>> [[None if p is None else float(p[0, 0]) for p in tr] for tr in person_tracks(frames)]
        [[0.0, 2.0, 4.0], [None, 500.0, 503.0]]
    """
    T = len(people)
    tracks: list[dict] = []  # {"last", "since", "picks": {t: keypoints}}
    for t, cands in enumerate(people):
        live = [k for k, tr in enumerate(tracks) if t - tr["seen"] <= FORGET_AFTER]
        pairs = sorted((median_distance(c[0], tracks[k]["last"]), i, k) for i, c in enumerate(cands) for k in live)
        used_c, used_k = set(), set()
        for d, i, k in pairs:
            if i in used_c or k in used_k or d > _gate(tracks[k]["last"], t - tracks[k]["seen"]):
                continue
            used_c.add(i)
            used_k.add(k)
            tracks[k].update(last=cands[i][0], seen=t)
            tracks[k]["picks"][t] = cands[i][0]
        for i, c in enumerate(cands):
            if i not in used_c:
                tracks.append({"last": c[0], "seen": t, "first": t, "picks": {t: c[0]}})
    kept = [tr for tr in tracks if len(tr["picks"]) >= min_frames]
    kept.sort(key=lambda tr: (-len(tr["picks"]), tr["first"]))
    return [[tr["picks"].get(t) for t in range(T)] for tr in kept]


def has_track_ids(people: list) -> bool:
    """Whether a file's detections carry the detector's own track ids (a third item per
    detection, e.g. AlphaPose's ``idx`` with ``--pose_track``): every detection has one, none
    repeats within a frame, and there are at least two (a file whose ids are all 0 has none)."""
    ids = [c[2] if len(c) > 2 else None for frame in people for c in frame]
    if not ids or any(i is None for i in ids):
        return False
    unique_in_frames = all(len({c[2] for c in frame}) == len(frame) for frame in people)
    return unique_in_frames and len(set(ids)) >= 2


def follow_track_id(people: list, start: np.ndarray) -> list[np.ndarray | None]:
    """The detections with the track id of detection ``start`` (one of ``people``'s keypoint
    arrays), ``None`` in the frames without it."""
    return _id_track(people, next(c[2] for frame in people for c in frame if c[0] is start))


def _id_track(people: list, pid) -> list[np.ndarray | None]:
    """The detections with track id ``pid``, ``None`` in the frames without it."""
    return [next((c[0] for c in frame if c[2] == pid), None) for frame in people]


def id_tracks(people: list, min_frames: int = 1) -> list[list[np.ndarray | None]]:
    """:func:`person_tracks` from the detector's own track ids (:func:`has_track_ids`): one
    track per id seen in at least ``min_frames`` frames, the most frames first (ties: the
    earliest first).

    Example:
        >>> kp = lambda x: np.array([[x, 0.0, 1.0], [x, 100.0, 1.0]])
        >>> frames = [[(kp(0.0), 0.9, 7)], [(kp(500.0), 0.5, 7), (kp(2.0), 0.9, 3)], [(kp(503.0), 0.9, 7)]]
        >>> [[None if p is None else float(p[0, 0]) for p in tr] for tr in id_tracks(frames)]
        [[0.0, 500.0, 503.0], [None, 2.0, None]]
    """
    first: dict = {}
    for t, frame in enumerate(people):
        for c in frame:
            first.setdefault(c[2], t)
    tracks = {pid: _id_track(people, pid) for pid in first}
    count = {pid: sum(p is not None for p in tr) for pid, tr in tracks.items()}
    keep = sorted((pid for pid in tracks if count[pid] >= min_frames), key=lambda pid: (-count[pid], first[pid]))
    return [tracks[pid] for pid in keep]
