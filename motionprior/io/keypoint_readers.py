"""Parsers of detector keypoint files (formats in :mod:`motionprior.io.keypoint_formats`).

Each returns the people of every frame, ``[[(keypoints (L, 3) [u_px, v_px, confidence], score,
track id or None), ...] per frame]`` with NaN rows for undetected keypoints, and the keypoint
count ``L`` that picks the layout (:mod:`motionprior.io.keypoint_layouts`).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import MotionPriorError
from .keypoint_layouts import COCO_FAMILY, HAND_KEYPOINTS
from .pickled_npz import read_npz

_COCO_COUNTS = tuple(COCO_FAMILY)
_HAND = len(HAND_KEYPOINTS)


def flat_keypoints(values, counts: tuple[int, ...], where: str) -> np.ndarray:
    """``(L, 3)`` from a flat ``[u, v, c] * L`` list, ``L`` in ``counts``."""
    try:
        a = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.ndim != 1 or len(a) % 3 or len(a) // 3 not in counts:
        raise MotionPriorError(f"{where}: keypoints must be a flat list of [u, v, confidence] for "
                               f"{_counts(counts)} points; got {np.shape(values)} values")
    return a.reshape(-1, 3)


def _counts(counts) -> str:
    c = [str(n) for n in counts]
    return c[0] if len(c) == 1 else ", ".join(c[:-1]) + " or " + c[-1]


def kind(data) -> str:
    return f"an object with keys {sorted(data)[:8]}" if isinstance(data, dict) else f"a JSON {type(data).__name__}"


def _one_count(people, where: str, default: int = 17, mixed: str | None = None) -> int:
    """The keypoint count of every detection (``default`` for a file with nobody); a file
    mixing counts is refused (``mixed``: the error's text, after ``where``)."""
    counts = {c[0].shape[0] for frame in people for c in frame}
    if len(counts) > 1:
        raise MotionPriorError(f"{where}: " + (mixed or f"the entries mix keypoint counts {sorted(counts)}; one "
                                                        "layout per file"))
    return counts.pop() if counts else default


def _frame_of_name(image_id: str, where: str) -> int:
    numbers = re.findall(r"\d+", Path(image_id).stem)
    if not numbers:
        raise MotionPriorError(f"{where}: image_id {image_id!r} holds no frame number (AlphaPose names frames "
                               "like '12.jpg')")
    return int(numbers[-1])


def _track_id(value):
    """A detector's track id (AlphaPose's ``idx``, which may be a list of one; MMPose's
    ``track_id``; OpenPose's ``person_id``, ``[-1]`` without ``--tracking``) as an int, or
    ``None`` (negative ids are "untracked")."""
    if isinstance(value, list) and len(value) >= 1:
        value = value[0]
    if (isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)
            and value == int(value) and value >= 0):
        return int(value)
    return None


def _score(kp: np.ndarray, given) -> float:
    if isinstance(given, (int, float)) and not isinstance(given, bool) and np.isfinite(given):
        return float(given)
    return float(np.nanmean(kp[:, 2])) if np.isfinite(kp[:, 2]).any() else 0.0


def coco_people(data, path: Path, first_image_id: int | None):
    """``(people per frame, keypoint count, image size (H, W) or None)`` of a COCO results list
    (AlphaPose's included) or a COCO annotation file."""
    size = None
    if isinstance(data, dict):
        if "annotations" not in data:
            raise MotionPriorError(f"{path}: a COCO keypoints file is a list of results or an object with "
                                   f"'annotations'; got {kind(data)}")
        images = data.get("images") or []
        sizes = {(im.get("height"), im.get("width")) for im in images if isinstance(im, dict)}
        if len(sizes) == 1 and all(isinstance(v, int) and v > 0 for v in next(iter(sizes))):
            size = next(iter(sizes))
        ids = [im["id"] for im in images if isinstance(im, dict) and isinstance(im.get("id"), int)]
        anns, flags = data["annotations"], True
    else:
        ids, anns, flags = [], data, False
    if not isinstance(anns, list):
        raise MotionPriorError(f"{path}: COCO 'annotations' must be a list; got a {type(anns).__name__}")
    rows, named = [], set()
    for i, a in enumerate(anns):
        where = f"{path}, entry {i}"
        image_id = a.get("image_id") if isinstance(a, dict) else None
        if not (isinstance(a, dict) and "keypoints" in a and isinstance(image_id, (int, str))
                and not isinstance(image_id, bool)):
            raise MotionPriorError(f"{where}: expected {{'image_id': int or file name, 'keypoints': [u, v, s] * L, "
                                   "...}")
        named.add(isinstance(image_id, str))
        frame = _frame_of_name(image_id, where) if isinstance(image_id, str) else image_id
        kp = flat_keypoints(a["keypoints"], _COCO_COUNTS, where)
        if flags:  # ground truth: v = 0 is "not labelled", 1 and 2 are labelled points
            kp[:, 2] = np.where(kp[:, 2] > 0, 1.0, np.nan)
        kp[~np.isfinite(kp[:, 2]) | (kp[:, 2] <= 0)] = np.nan
        rows.append((frame, kp, _score(kp, a.get("score")), _track_id(a.get("idx"))))
        ids.append(frame)
    if not rows:
        raise MotionPriorError(f"{path}: no keypoint entries")
    if len(named) > 1:
        raise MotionPriorError(f"{path}: image ids mix numbers and file names")
    # AlphaPose on a video names frame t "t.jpg" and leaves out frames with nobody: 0 is the first
    video_names = named == {True} and all(Path(str(a["image_id"])).stem.isdigit() for a in anns)
    start = (0 if video_names else min(ids)) if first_image_id is None else int(first_image_id)
    if min(ids) < start:
        raise MotionPriorError(f"{path}: image id {min(ids)} comes before first_image_id={start}")
    people = [[] for _ in range(max(ids) - start + 1)]
    for frame, kp, score, pid in rows:
        people[frame - start].append((kp, score, pid))
    return people, _one_count(people, str(path)), size


def is_mmpose(data) -> bool:
    """Whether a JSON document is MMPose's predictions."""
    if isinstance(data, dict):
        return "instance_info" in data
    return isinstance(data, list) and len(data) > 0 and isinstance(data[0], dict) and "instances" in data[0]


def mmpose_people(data, path: Path):
    """``(people per frame, keypoint count)`` of MMPose predictions: a list of ``{"frame_id",
    "instances"}`` (a video), optionally inside ``{"meta_info", "instance_info"}``, or one
    image's list of instances."""
    frames = data["instance_info"] if isinstance(data, dict) else data
    if not isinstance(frames, list) or not frames:
        raise MotionPriorError(f"{path}: MMPose 'instance_info' must be a non-empty list")
    if all(isinstance(f, dict) and "keypoints" in f for f in frames):  # one image's instances
        frames = [{"frame_id": 0, "instances": frames}]
    ids = []
    for i, f in enumerate(frames):
        if not (isinstance(f, dict) and isinstance(f.get("frame_id"), int) and isinstance(f.get("instances"), list)):
            raise MotionPriorError(f"{path}, frame entry {i}: expected {{'frame_id': int, 'instances': [...]}}")
        ids.append(f["frame_id"])
    start = min(ids)
    people = [[] for _ in range(max(ids) - start + 1)]
    for f in frames:
        for k, inst in enumerate(f["instances"]):
            where = f"{path}, frame_id {f['frame_id']}, instance {k}"
            if not (isinstance(inst, dict) and "keypoints" in inst):
                raise MotionPriorError(f"{where}: expected {{'keypoints': [[u, v], ...], 'keypoint_scores': [...]}}")
            try:
                xy = np.asarray(inst["keypoints"], dtype=np.float64)
                sc = np.asarray(inst.get("keypoint_scores", np.ones(len(xy))), dtype=np.float64)
            except (TypeError, ValueError):
                xy, sc = np.zeros((0, 0)), np.zeros(0)
            if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] not in _COCO_COUNTS or sc.shape != (xy.shape[0],):
                raise MotionPriorError(f"{where}: keypoints must be [[u, v], ...] for {_counts(_COCO_COUNTS)} "
                                       f"points with one score each; got {xy.shape} and {sc.shape}")
            kp = np.concatenate([xy, sc[:, None]], 1)
            kp[~np.isfinite(kp).all(1) | (kp[:, 2] <= 0)] = np.nan
            pid = _track_id(inst.get("track_id"))
            people[f["frame_id"] - start].append((kp, _score(kp, inst.get("bbox_score")), pid))
    return people, _one_count(people, str(path))


_FRAME_NUMBER = re.compile(r"(\d+)_keypoints\.json$")


def _hand(person: dict, key: str, where: str) -> np.ndarray:
    values = person.get(key)
    if not values:  # OpenPose writes [] without --hand
        return np.full((_HAND, 3), np.nan)
    return flat_keypoints(values, (_HAND,), f"{where}, {key}")


def openpose_people(files: list[Path], docs: list):
    """``(people per frame, keypoint count)`` of OpenPose files ``files`` with their JSON
    content ``docs`` (frame = the number in each file's name, or the sorted order where the
    names have none). Each person's keypoints are the pose's (25 or 18), then the left and
    right hands' 21 each (NaN without ``--hand``)."""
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
            where = f"{f}, people[{i}]"
            if not isinstance(person, dict) or "pose_keypoints_2d" not in person:
                raise MotionPriorError(f"{where}: no 'pose_keypoints_2d'")
            pose = flat_keypoints(person["pose_keypoints_2d"], (25, 18), where)
            kp = np.concatenate([pose, _hand(person, "hand_left_keypoints_2d", where),
                                 _hand(person, "hand_right_keypoints_2d", where)])
            kp[kp[:, 2] <= 0] = np.nan
            people[t].append((kp, float(np.nansum(pose[:, 2])), _track_id(person.get("person_id"))))
    return people, _one_count(people, str(files[0].parent), default=25 + 2 * _HAND,
                              mixed="the files mix BODY_25 and COCO-18 keypoints")


def videopose3d_people(path: Path, entry: str | None):
    """``(people per frame, layout name in LAYOUTS, image size (H, W) or None)`` of a VideoPose3D
    ``.npz``: a dataset file (``prepare_data_2d_custom.py``'s, COCO layout, or the Human3.6M
    ones, layout ``h36m``; ``entry`` picks its video) or the per-video Detectron2 file of
    ``infer_video_d2.py``."""
    members = read_npz(path)
    if "positions_2d" in members:
        return _videopose3d_dataset(members, path, entry)
    if "keypoints" in members and "boxes" in members:
        if entry is not None:
            raise MotionPriorError(f"{path}: entry names a video of a VideoPose3D dataset file; this is one "
                                   "video's Detectron2 file")
        return _detectron_video(members, path)
    raise MotionPriorError(f"{path}: not a VideoPose3D keypoints file (expected positions_2d and metadata, or "
                           f"Detectron2's boxes and keypoints); its members are {sorted(members)}")


def _item(value):
    return value.item() if isinstance(value, np.ndarray) and value.dtype == object and value.ndim == 0 else value


def _videopose3d_entries(positions: dict, path: Path) -> dict:
    """Entry name -> ``(T, 17, 2+)`` keypoints of a dataset file's ``positions_2d``: ``{video:
    {"custom": [keypoints]}}`` (prepare_data_2d_custom.py; named ``video``) or ``{subject: {action:
    [keypoints per camera]}}`` (the Human3.6M files; named ``subject/action/camera``). An action
    named ``custom`` alone, or a single camera, is left out of the name."""
    entries = {}
    for video, actions in positions.items():
        if not isinstance(actions, dict):
            raise MotionPriorError(f"{path}: positions_2d[{video!r}] must be a dict {{'custom' or action: "
                                   f"[keypoints per camera]}}; got {type(actions).__name__}")
        for action, cams in actions.items():
            if not isinstance(cams, (list, tuple)) or not cams:
                raise MotionPriorError(f"{path}: positions_2d[{video!r}][{action!r}] must be a list of keypoint "
                                       f"arrays, one per camera; got {type(cams).__name__}")
            for c, kp in enumerate(cams):
                parts = [str(video)] + ([] if action == "custom" and len(actions) == 1 else [str(action)])
                entries["/".join(parts + ([str(c)] if len(cams) > 1 else []))] = kp
    return entries


def _videopose3d_dataset(members: dict, path: Path, entry: str | None):
    positions, meta = _item(members["positions_2d"]), _item(members.get("metadata"))
    if not isinstance(positions, dict) or not positions:
        raise MotionPriorError(f"{path}: positions_2d must be a dict {{video: {{'custom': [keypoints]}}}}")
    meta = meta if isinstance(meta, dict) else {}
    layout = meta.get("layout_name", "coco")
    if layout not in ("coco", "h36m"):
        raise MotionPriorError(f"{path}: layout {layout!r}; VideoPose3D files are read in the 'coco' and 'h36m' "
                               "layouts")
    entries = _videopose3d_entries(positions, path)
    if entry is None:
        if len(entries) > 1:
            raise MotionPriorError(f"{path} holds {len(entries)} videos {sorted(entries)[:10]}; name one with "
                                   "entry= (motionprior lift --entry)")
        entry = next(iter(entries))
    if entry not in entries:
        raise MotionPriorError(f"{path}: no video {entry!r}; it holds {sorted(entries)[:10]}")
    try:
        kp = np.asarray(entries[entry], dtype=np.float64)
    except (TypeError, ValueError):
        kp = np.zeros(0)
    if kp.ndim != 3 or kp.shape[1] != 17 or kp.shape[2] < 2:
        raise MotionPriorError(f"{path}: the keypoints of {entry!r} must be (T, 17, 2) pixels; got {np.shape(kp)}")
    kp = np.concatenate([kp[..., :2], np.ones(kp.shape[:2] + (1,))], -1)  # the file keeps no scores
    kp[~np.isfinite(kp).all(-1)] = np.nan
    res = (meta.get("video_metadata") or {}).get(entry.split("/")[0]) or {}
    return [[(k, 1.0, None)] for k in kp], layout, _size(res, path)


def _size(res, path: Path):
    h, w = (res.get("h"), res.get("w")) if isinstance(res, dict) else (None, None)
    if h is None and w is None:
        return None
    if not all(isinstance(v, (int, np.integer)) and v > 0 for v in (h, w)):
        raise MotionPriorError(f"{path}: the video's size must be positive pixels {{'w', 'h'}}; got {res!r}")
    return int(h), int(w)


def _detectron_video(members: dict, path: Path):
    boxes, keypoints = members["boxes"], members["keypoints"]
    if len(boxes) != len(keypoints):
        raise MotionPriorError(f"{path}: {len(boxes)} frames of boxes but {len(keypoints)} of keypoints")
    people = []
    for t, (bb, kp) in enumerate(zip(boxes, keypoints)):
        bb, kp = np.asarray(bb[1], dtype=np.float64), np.asarray(kp[1], dtype=np.float64)
        frame = []
        if len(bb) and len(kp):
            if bb.ndim != 2 or bb.shape[1] < 5 or kp.ndim != 3 or kp.shape[1:] != (4, 17) or len(kp) != len(bb):
                raise MotionPriorError(f"{path}, frame {t}: expected boxes (n, 5) and keypoints (n, 4, 17); got "
                                       f"{bb.shape} and {kp.shape}")
            for box, k in zip(bb, kp):
                xy = k[:2].T
                row = np.concatenate([xy, np.ones((17, 1))], 1)  # the score row is a heatmap peak, not a probability
                row[~np.isfinite(xy).all(1)] = np.nan
                frame.append((row, float(box[4]), None))
        people.append(frame)
    return people, "coco", _size(_item(members.get("metadata")), path)
