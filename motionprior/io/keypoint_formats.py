"""Other detectors' 2D keypoints: COCO's 17 and OpenPose's BODY_25 / COCO-18, onto the 20 body points.

Most 2D pose detectors (HRNet, ViTPose, RTMPose, Detectron2, OpenPose) write one of these, so a
track from any of them can be lifted (``motionprior lift``) or guide the tracker. Pixels are the
video's own, ``u`` right, ``v`` down; "left" is the person's left.

=============  ================================================  ==============================
body point     COCO-17 keypoints (weights)                       OpenPose (BODY_25, COCO-18)
=============  ================================================  ==============================
pelvis         left_hip, right_hip (1/2 each)                    the same
chest          both shoulders and both hips (1/4 each)           the same
neck           left_shoulder, right_shoulder (1/2 each)          the same (not OpenPose's neck,
                                                                 which sits higher)
head           left_ear, right_ear (1/2 each)                    the same
shoulder ...   the same-named keypoint (shoulder, elbow, wrist,  the same
ankle          hip, knee, ankle)
hand           none: missing                                     none: missing
toe            none: missing                                     BODY_25: big_toe, small_toe
                                                                 (1/2 each); COCO-18: missing
=============  ================================================  ==============================

The missing points are left to the prior. On eight held-out CMU motions (P-MPJPE over all 20
points, clean 2D / variant e): all 20 points 41.8 / 51.1 mm, without the hands (BODY_25) 45.8 /
55.6, without hands and toes (COCO-17) 50.0 / 62.4; on COCO's 16 points alone, 33.1 / 41.3
with all 20 given and 36.5 / 46.5 with COCO's.

File formats read by :func:`load_keypoints`:

- COCO keypoint **results**: a list of ``{"image_id", "keypoints": [u, v, score] * 17,
  "score"}``, or a COCO **annotation** file (``{"images", "annotations"}``; ``v`` flags 0 / 1 / 2,
  where 0 is "not labelled" and becomes missing). Frame ``t`` is image id ``first_image_id + t``
  (default: the smallest image id in the file, so a file whose first frames have no person must
  say where it starts).
- OpenPose ``--write_json`` output: one ``{"people": [{"pose_keypoints_2d": [...]}]}`` file per
  frame, named ``..._<frame number>_keypoints.json``; pass the folder (or one file). Points at
  ``(0, 0)`` with confidence 0 are OpenPose's "not detected".
- Where a frame holds several people, :func:`load_keypoints` follows the first frame's most
  confident one (or, with ``box`` and ``frame``, the one of that frame with the most keypoints
  in the box, forward and backward from there), and :func:`load_people` follows every one; how
  a person is matched from frame to frame is in :mod:`motionprior.io.people`.

Example:
    >>> import numpy as np
    >>> kp = np.zeros((1, 17, 3)); kp[..., 2] = 0.9
    >>> kp[0, COCO_KEYPOINTS.index("left_hip"), :2] = (110, 200)
    >>> kp[0, COCO_KEYPOINTS.index("right_hip"), :2] = (90, 200)
    >>> points, conf = coco_to_body(kp)
    >>> points[0, 0].tolist(), round(float(conf[0, 0]), 2), bool(np.isnan(points[0, 7]).all())   # pelvis; l_hand
    ([100.0, 200.0], 0.9, True)
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import MotionPriorError
from ..skeleton import JOINT_NAMES
from .keypoints2d import Keypoints2D, keypoints_from_json, landmarks_to_body, mapping_weights, read_json
from .people import follow_from_box, follow_person, person_tracks

#: COCO's 17 person keypoints, in their index order.
COCO_KEYPOINTS: tuple[str, ...] = (
    "nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee",
    "right_knee", "left_ankle", "right_ankle",
)
#: OpenPose's BODY_25 keypoints, in their index order.
OPENPOSE_BODY25: tuple[str, ...] = (
    "nose", "neck", "right_shoulder", "right_elbow", "right_wrist", "left_shoulder", "left_elbow",
    "left_wrist", "mid_hip", "right_hip", "right_knee", "right_ankle", "left_hip", "left_knee",
    "left_ankle", "right_eye", "left_eye", "right_ear", "left_ear", "left_big_toe", "left_small_toe",
    "left_heel", "right_big_toe", "right_small_toe", "right_heel",
)
#: OpenPose's older COCO-18 keypoints (BODY_25 without the mid-hip and feet).
OPENPOSE_COCO18: tuple[str, ...] = tuple(n for n in OPENPOSE_BODY25 if n != "mid_hip" and "toe" not in n
                                         and "heel" not in n)


def _body_mapping(toes: bool) -> dict[str, tuple[tuple[str, float], ...]]:
    m = {
        "pelvis": (("left_hip", 0.5), ("right_hip", 0.5)),
        "chest": (("left_shoulder", 0.25), ("right_shoulder", 0.25), ("left_hip", 0.25), ("right_hip", 0.25)),
        "neck": (("left_shoulder", 0.5), ("right_shoulder", 0.5)),
        "head": (("left_ear", 0.5), ("right_ear", 0.5)),
    }
    for s, side in (("l", "left"), ("r", "right")):
        for part in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
            m[f"{s}_{part}"] = ((f"{side}_{part}", 1.0),)
        m[f"{s}_hand"] = ()
        m[f"{s}_toe"] = ((f"{side}_big_toe", 0.5), (f"{side}_small_toe", 0.5)) if toes else ()
    return {name: m[name] for name in JOINT_NAMES}


#: Body point -> ``((COCO keypoint, weight), ...)``; ``()`` where COCO has none.
COCO_TO_BODY = _body_mapping(toes=False)
#: Body point -> ``((BODY_25 keypoint, weight), ...)``.
OPENPOSE_TO_BODY = _body_mapping(toes=True)
_WEIGHTS = {17: mapping_weights(COCO_TO_BODY, COCO_KEYPOINTS),
            25: mapping_weights(OPENPOSE_TO_BODY, OPENPOSE_BODY25),
            18: mapping_weights(_body_mapping(toes=False), OPENPOSE_COCO18)}


def _keypoint_array(keypoints, counts: tuple[int, ...], what: str) -> np.ndarray:
    """``(T, L, 3)`` float64 from ``(T, L, 2 | 3)`` or ``(L, 2 | 3)``, confidence 1 where absent."""
    kp = np.asarray(keypoints, dtype=np.float64)
    if kp.ndim == 2:
        kp = kp[None]
    if kp.ndim != 3 or kp.shape[1] not in counts or kp.shape[2] not in (2, 3):
        raise MotionPriorError(f"{what}: keypoints must have shape (T, L, 2) or (T, L, 3) [u_px, v_px, confidence] "
                               f"with L in {list(counts)}; got {tuple(kp.shape)}")
    if kp.shape[2] == 2:
        kp = np.concatenate([kp, np.where(np.isfinite(kp).all(-1, keepdims=True), 1.0, np.nan)], -1)
    return kp


def coco_to_body(keypoints) -> tuple[np.ndarray, np.ndarray]:
    """COCO's 17 keypoints onto the 20 body points (table in the module docstring).

    Args:
        keypoints: ``(T, 17, 3)`` ``[u_px, v_px, confidence]`` (or ``(T, 17, 2)``: confidence 1)
            in :data:`COCO_KEYPOINTS` order; NaN where undetected.

    Returns:
        ``points`` ``(T, 20, 2)`` float32 pixels (hands and toes NaN) and ``confidence``
        ``(T, 20)`` float32 in ``[0, 1]``, the smallest among the keypoints used.
    """
    kp = _keypoint_array(keypoints, (17,), "coco_to_body")
    return landmarks_to_body(kp, _WEIGHTS[17])


def openpose_to_body(keypoints) -> tuple[np.ndarray, np.ndarray]:
    """OpenPose's BODY_25 (or COCO-18) keypoints onto the 20 body points.

    Args:
        keypoints: ``(T, 25, 3)`` in :data:`OPENPOSE_BODY25` order or ``(T, 18, 3)`` in
            :data:`OPENPOSE_COCO18` order, ``[u_px, v_px, confidence]``. A point with
            confidence 0 is OpenPose's "not detected" and comes out missing.

    Returns:
        ``points`` ``(T, 20, 2)`` float32 pixels and ``confidence`` ``(T, 20)`` float32.

    Example:
        >>> kp = np.zeros((1, 25, 3))
        >>> points, conf = openpose_to_body(kp)            # nothing detected
        >>> bool(np.isnan(points).all()), float(conf.max())
        (True, 0.0)
    """
    kp = _keypoint_array(keypoints, (25, 18), "openpose_to_body").copy()
    kp[kp[..., 2] <= 0] = np.nan
    return landmarks_to_body(kp, _WEIGHTS[kp.shape[1]])


def _stack(chosen: list[np.ndarray | None], count: int) -> np.ndarray:
    kp = np.full((len(chosen), count, 3), np.nan)
    for t, c in enumerate(chosen):
        if c is not None:
            kp[t] = c
    return kp


def _flat_keypoints(values, count_options: tuple[int, ...], where: str) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.ndim != 1 or len(a) % 3 or len(a) // 3 not in count_options:
        raise MotionPriorError(f"{where}: keypoints must be a flat list of [u, v, confidence] for "
                               f"{' or '.join(map(str, count_options))} points; got {np.shape(values)} values")
    return a.reshape(-1, 3)


def _coco_people(data, path: Path, first_image_id: int | None):
    """``(people per frame, image size or None)`` of a COCO results list or annotation file."""
    size = None
    if isinstance(data, dict):
        if "annotations" not in data:
            raise MotionPriorError(f"{path}: a COCO keypoints file is a list of results or an object with "
                                   f"'annotations'; got {_kind(data)}")
        images = data.get("images") or []
        sizes = {(im.get("height"), im.get("width")) for im in images if isinstance(im, dict)}
        if len(sizes) == 1 and all(isinstance(v, int) and v > 0 for v in next(iter(sizes))):
            size = next(iter(sizes))
        ids = [im["id"] for im in images if isinstance(im, dict) and "id" in im]
        anns, flags = data["annotations"], True
    else:
        ids, anns, flags = [], data, False
    if not isinstance(anns, list):
        raise MotionPriorError(f"{path}: COCO 'annotations' must be a list; got a {type(anns).__name__}")
    rows = []
    for i, a in enumerate(anns):
        if not (isinstance(a, dict) and "keypoints" in a and isinstance(a.get("image_id"), int)):
            raise MotionPriorError(f"{path}, entry {i}: expected {{'image_id': int, 'keypoints': [u, v, s] * 17, ...}}")
        kp = _flat_keypoints(a["keypoints"], (17,), f"{path}, entry {i}")
        if flags:  # ground truth: v = 0 is "not labelled", 1 and 2 are labelled points
            kp[:, 2] = np.where(kp[:, 2] > 0, 1.0, np.nan)
        kp[~np.isfinite(kp[:, 2]) | (kp[:, 2] <= 0)] = np.nan
        score = a.get("score", np.nanmean(kp[:, 2]) if np.isfinite(kp[:, 2]).any() else 0.0)
        rows.append((a["image_id"], kp, float(score)))
        ids.append(a["image_id"])
    if not rows:
        raise MotionPriorError(f"{path}: no keypoint entries")
    start = min(ids) if first_image_id is None else int(first_image_id)
    if min(ids) < start:
        raise MotionPriorError(f"{path}: image id {min(ids)} comes before first_image_id={start}")
    people = [[] for _ in range(max(ids) - start + 1)]
    for image_id, kp, score in rows:
        people[image_id - start].append((kp, score))
    return people, size


_FRAME_NUMBER = re.compile(r"(\d+)_keypoints\.json$")


def _openpose_people(files: list[Path], docs: list) -> tuple[list, int]:
    """People per frame of OpenPose files ``files`` with their JSON content ``docs`` (frame =
    the number in each file's name, or the sorted order where the names have none), and the
    keypoint count (25 or 18)."""
    numbers = [_FRAME_NUMBER.search(f.name) for f in files]
    if all(numbers):
        frames = [int(m.group(1)) for m in numbers]
        frames = [f - min(frames) for f in frames]
    else:
        frames = list(range(len(files)))
    people = [[] for _ in range(max(frames) + 1)]
    for f, data, t in zip(files, docs, frames):
        if not isinstance(data, dict) or not isinstance(data.get("people"), list):
            raise MotionPriorError(f"{f}: an OpenPose file is an object with a 'people' list")
        for i, person in enumerate(data["people"]):
            if not isinstance(person, dict) or "pose_keypoints_2d" not in person:
                raise MotionPriorError(f"{f}, people[{i}]: no 'pose_keypoints_2d'")
            kp = _flat_keypoints(person["pose_keypoints_2d"], (25, 18), f"{f}, people[{i}]")
            kp[kp[:, 2] <= 0] = np.nan
            people[t].append((kp, float(np.nansum(kp[:, 2]))))
    counts = {kp.shape[0] for frame in people for kp, _ in frame}
    if len(counts) > 1:
        raise MotionPriorError(f"{files[0].parent}: the files mix BODY_25 and COCO-18 keypoints")
    return people, (counts.pop() if counts else 25)


def _check_size_rate(image_size, fps, where: str):
    if image_size is not None:
        ok = len(image_size) == 2 and all(isinstance(v, (int, np.integer)) and v > 0 for v in image_size)
        if not ok:
            raise MotionPriorError(f"{where}: image_size must be (height, width) in pixels; got {image_size!r}")
        image_size = (int(image_size[0]), int(image_size[1]))
    if fps is not None and not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
        raise MotionPriorError(f"{where}: fps must be a positive number; got {fps!r}")
    return image_size, (None if fps is None else float(fps))


def load_keypoints(path: str | os.PathLike, image_size: tuple[int, int] | None = None, fps: float | None = None,
                   first_image_id: int | None = None, box=None, frame: int = 0) -> Keypoints2D:
    """Read 2D keypoints of any supported kind onto the 20 body points.

    Args:
        path: motionprior's ``detections.json`` / ``track.json``, a MediaPipe Pose JSON, a COCO
            keypoints JSON (results list or annotation file), or OpenPose output (a folder of
            per-frame ``*_keypoints.json`` files, or one of them).
        image_size: ``(height, width)`` pixels, for formats that do not store it (a file that
            does must agree).
        fps: frames per second, likewise.
        first_image_id: COCO only: the image id of frame 0 (default: the smallest in the file).
        box, frame: COCO and OpenPose, for files with several people: ``(x0, y0, x1, y1)``
            pixels; the person followed (forward and backward) is the one of frame ``frame``
            with the most keypoints inside it. By default, the first frame's most confident.

    Returns:
        a :class:`~motionprior.io.keypoints2d.Keypoints2D` with one row per frame;
        ``width``/``height``/``fps`` are ``None`` where neither the file nor the caller gives
        them.

    Example:
        >>> import json, tempfile, os
        >>> kp = [0.0] * 51; kp[11 * 3: 13 * 3] = [110, 200, 0.9, 90, 200, 0.8]   # the hips
        >>> p = os.path.join(tempfile.mkdtemp(), "coco.json")
        >>> json.dump([{"image_id": 1, "keypoints": kp, "score": 0.9}], open(p, "w"))
        >>> k = load_keypoints(p, fps=25)
        >>> k.points.shape, k.points[0, 0].tolist(), k.fps, k.image_size
        ((1, 20, 2), [100.0, 200.0], 25.0, None)
    """
    path = Path(path)
    image_size, fps = _check_size_rate(image_size, fps, str(path))
    src = _source(path, image_size, first_image_id)
    if not isinstance(src, _People):
        if box is not None:
            raise MotionPriorError(f"{path}: box picks one of several people in COCO and OpenPose files; this file "
                                   "holds one person per frame")
        return _single(src, path, image_size, fps)
    chosen = follow_person(src.people) if box is None else follow_from_box(src.people, frame, box, str(path))
    return _given(*src.to_body(_stack(chosen, src.count)), src.size, fps, str(path))


def load_people(path: str | os.PathLike, image_size: tuple[int, int] | None = None, fps: float | None = None,
                first_image_id: int | None = None, min_frames: int = 11) -> list[Keypoints2D]:
    """Every person of a COCO or OpenPose keypoints file, each followed through the frames
    (:func:`~motionprior.io.people.person_tracks`).

    Args:
        path, image_size, fps, first_image_id: as for :func:`load_keypoints`.
        min_frames: leave out people seen in fewer frames (default 11, one snippet).

    Returns:
        one :class:`~motionprior.io.keypoints2d.Keypoints2D` per person, each with a row for
        every frame of the file (NaN where that person is not seen), the most frames first.
        A file of another kind holds one person and gives a list of one.
    """
    path = Path(path)
    image_size, fps = _check_size_rate(image_size, fps, str(path))
    if not (isinstance(min_frames, int) and min_frames >= 1):
        raise MotionPriorError(f"{path}: min_frames must be a positive integer; got {min_frames!r}")
    src = _source(path, image_size, first_image_id)
    if not isinstance(src, _People):
        return [_single(src, path, image_size, fps)]
    return [_given(*src.to_body(_stack(tr, src.count)), src.size, fps, f"{path} (person {k})")
            for k, tr in enumerate(person_tracks(src.people, min_frames))]


@dataclass(frozen=True)
class _People:
    """A COCO or OpenPose file: the people of every frame, how their keypoints map onto the
    body points, how many keypoints each has, and the image size ``(H, W)`` or ``None``."""

    people: list
    to_body: Callable
    count: int
    size: tuple[int, int] | None


def _source(path: Path, image_size, first_image_id):
    """:class:`_People` of a COCO or OpenPose file (or folder), else the file's JSON content."""
    if path.is_dir():
        files = sorted(path.glob("*_keypoints.json")) or sorted(path.glob("*.json"))
        if not files:
            raise MotionPriorError(f"{path}: a keypoints folder must hold OpenPose *_keypoints.json files; found none")
        return _openpose(files, [read_json(f) for f in files], image_size)
    if not path.is_file():
        raise MotionPriorError(f"{path}: no such file or folder")
    data = read_json(path)
    if isinstance(data, dict) and "people" in data:
        return _openpose([path], [data], image_size)
    if isinstance(data, list) or (isinstance(data, dict) and "annotations" in data):
        people, size = _coco_people(data, path, first_image_id)
        if size is not None and image_size is not None and size != image_size:
            raise MotionPriorError(f"{path}: its images are {size[1]}x{size[0]} px, but image_size says "
                                   f"{image_size[1]}x{image_size[0]}")
        return _People(people, coco_to_body, 17, image_size or size)
    return data


def _openpose(files: list[Path], docs: list, image_size) -> _People:
    people, count = _openpose_people(files, docs)
    return _People(people, openpose_to_body, count, image_size)


def _single(data, path: Path, image_size, fps) -> Keypoints2D:
    """A one-person file (motionprior's points or MediaPipe) from its content ``data``, checked
    against the caller's ``image_size`` and ``fps``."""
    if not (isinstance(data, dict) and ("joint_names" in data or "frames" in data)):
        raise MotionPriorError(
            f"{path}: not a keypoints file this reads; expected motionprior's points (joint_names, frames), "
            "MediaPipe Pose (width, height, fps, frames), COCO keypoints (a list of results, or images and "
            f"annotations) or OpenPose (people); got {_kind(data)}")
    kp = keypoints_from_json(data, path)
    if image_size is not None and kp.image_size != image_size:
        raise MotionPriorError(f"{path}: the file is for {kp.width}x{kp.height} px frames, but image_size says "
                               f"{image_size[1]}x{image_size[0]}")
    if fps is not None and abs(kp.fps - fps) > 1e-3:
        raise MotionPriorError(f"{path}: the file says {kp.fps:g} frames/s, but fps says {fps:g}")
    return kp


def _kind(data) -> str:
    return f"an object with keys {sorted(data)[:8]}" if isinstance(data, dict) else f"a JSON {type(data).__name__}"


def _given(points, confidence, image_size, fps, source) -> Keypoints2D:
    points.setflags(write=False)
    confidence.setflags(write=False)
    h, w = (None, None) if image_size is None else image_size
    return Keypoints2D(points, confidence, w, h, fps, source)
