"""2D keypoints from detectors and annotations, mapped onto the 20 body points.

Pixels are in the video's own resolution, ``u`` right and ``v`` down (OpenCV). "Left" always
means the person's left, for MediaPipe, JHMDB and :data:`~motionprior.skeleton.JOINT_NAMES`
alike; a person facing the camera has their left side on the image's right.

MediaPipe Pose (33 landmarks) -> body points, :data:`MEDIAPIPE_TO_BODY`. Each body point is a
weighted mean of landmarks; its confidence is the smallest visibility among them.

=============  ==========================================================================
body point     MediaPipe landmarks (weights)
=============  ==========================================================================
pelvis         left_hip, right_hip (1/2 each)
chest          left_shoulder, right_shoulder, left_hip, right_hip (1/4 each) = mid-torso
neck           left_shoulder, right_shoulder (1/2 each)
head           left_ear, right_ear (1/2 each)
l_shoulder     left_shoulder
l_elbow        left_elbow
l_wrist        left_wrist
l_hand         left_index, left_pinky (1/2 each): the knuckles
l_hip          left_hip
l_knee         left_knee
l_ankle        left_ankle
l_toe          left_foot_index
r_*            the same with the right_* landmarks
=============  ==========================================================================

JHMDB ground truth (15 joints) -> body points, :data:`JHMDB_TO_BODY`:

=============  ===========  ============================================================
JHMDB joint    body point   note
=============  ===========  ============================================================
neck           neck         JHMDB's neck sits a few pixels above the shoulder line
belly          chest        belly is half way between neck and hips, like our 2D chest
face           head         face centre; our 2D head is the ears' midpoint (close in
                            front views, up to half a head apart in profile)
r/l_shoulder   r/l_shoulder
r/l_hip        r/l_hip
r/l_elbow      r/l_elbow
r/l_knee       r/l_knee
r/l_wrist      r/l_wrist
r/l_ankle      r/l_ankle
=============  ===========  ============================================================

JHMDB has no hands, toes or pelvis: :func:`jhmdb_to_body` leaves those NaN.

Example:
    >>> import numpy as np
    >>> from motionprior.io.keypoints2d import mediapipe_to_body, MEDIAPIPE_LANDMARKS
    >>> lm = np.zeros((1, 33, 3)); lm[..., 2] = 1.0
    >>> lm[0, MEDIAPIPE_LANDMARKS.index("left_hip"), :2] = (110, 200)
    >>> lm[0, MEDIAPIPE_LANDMARKS.index("right_hip"), :2] = (90, 200)
    >>> points, conf = mediapipe_to_body(lm)
    >>> points[0, 0].tolist(), float(conf[0, 0])   # pelvis
    ([100.0, 200.0], 1.0)
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MotionPriorError
from ..skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS

#: MediaPipe Pose's 33 landmark names, in its index order.
MEDIAPIPE_LANDMARKS: tuple[str, ...] = (
    "nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner", "right_eye",
    "right_eye_outer", "left_ear", "right_ear", "mouth_left", "mouth_right", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_pinky",
    "right_pinky", "left_index", "right_index", "left_thumb", "right_thumb", "left_hip",
    "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel",
    "right_heel", "left_foot_index", "right_foot_index",
)
def _side_map(s: str, side: str) -> dict[str, tuple[tuple[str, float], ...]]:
    return {
        f"{s}_shoulder": ((f"{side}_shoulder", 1.0),),
        f"{s}_elbow": ((f"{side}_elbow", 1.0),),
        f"{s}_wrist": ((f"{side}_wrist", 1.0),),
        f"{s}_hand": ((f"{side}_index", 0.5), (f"{side}_pinky", 0.5)),
        f"{s}_hip": ((f"{side}_hip", 1.0),),
        f"{s}_knee": ((f"{side}_knee", 1.0),),
        f"{s}_ankle": ((f"{side}_ankle", 1.0),),
        f"{s}_toe": ((f"{side}_foot_index", 1.0),),
    }


#: Body point -> ``((landmark, weight), ...)``; weights sum to 1. See the module docstring.
MEDIAPIPE_TO_BODY: dict[str, tuple[tuple[str, float], ...]] = {
    "pelvis": (("left_hip", 0.5), ("right_hip", 0.5)),
    "chest": (("left_shoulder", 0.25), ("right_shoulder", 0.25), ("left_hip", 0.25), ("right_hip", 0.25)),
    "neck": (("left_shoulder", 0.5), ("right_shoulder", 0.5)),
    "head": (("left_ear", 0.5), ("right_ear", 0.5)),
    **_side_map("l", "left"),
    **_side_map("r", "right"),
}
MEDIAPIPE_TO_BODY = {name: MEDIAPIPE_TO_BODY[name] for name in JOINT_NAMES}  # JOINT_NAMES order


def mapping_weights(mapping: dict[str, tuple[tuple[str, float], ...]], names: tuple[str, ...]) -> np.ndarray:
    """``(20, L)`` weights of a detector's ``L`` keypoints ``names`` in each body point, from
    ``mapping`` (body point -> ``((keypoint, weight), ...)``; a body point it leaves out, or
    maps to ``()``, has no keypoint and comes out missing)."""
    index = {n: i for i, n in enumerate(names)}
    w = np.zeros((NUM_JOINTS, len(names)))
    for name, terms in mapping.items():
        for lm, weight in terms:
            w[JOINT_INDEX[name], index[lm]] = weight
    return w


def landmarks_to_body(landmarks: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Body points of detector keypoints ``(T, L, 3)`` ``[u_px, v_px, confidence]`` (NaN where
    undetected) under :func:`mapping_weights` ``(20, L)``.

    Returns:
        ``points`` ``(T, 20, 2)`` float32 pixels, NaN where any keypoint used is NaN or the body
        point has none; ``confidence`` ``(T, 20)`` float32, the smallest confidence among the
        keypoints used (clipped to ``[0, 1]``; 0 where the point is NaN).
    """
    xy = landmarks[..., :2]
    vis = np.clip(landmarks[..., 2], 0.0, 1.0)
    points = np.einsum("jl,tlc->tjc", weights, np.nan_to_num(xy))
    used = weights > 0  # (20, L)
    bad = np.isnan(landmarks).any(-1)  # (T, L)
    missing = (bad[:, None, :] & used[None]).any(-1) | ~used.any(1)[None]  # (T, 20)
    conf = np.where(used[None], np.nan_to_num(vis, nan=0.0)[:, None, :], np.inf).min(-1)
    points[missing] = np.nan
    conf[missing] = 0.0
    return points.astype(np.float32), conf.astype(np.float32)


_MP_WEIGHTS = mapping_weights(MEDIAPIPE_TO_BODY, MEDIAPIPE_LANDMARKS)  # (20, 33)

#: JHMDB's 15 joints, in the order of ``pos_img`` / the YAML matrices' columns.
JHMDB_JOINTS: tuple[str, ...] = (
    "neck", "belly", "face", "r_shoulder", "l_shoulder", "r_hip", "l_hip", "r_elbow", "l_elbow",
    "r_knee", "l_knee", "r_wrist", "l_wrist", "r_ankle", "l_ankle",
)
#: JHMDB joint -> the body point it is compared with. See the module docstring.
JHMDB_TO_BODY: dict[str, str] = {
    "neck": "neck", "belly": "chest", "face": "head",
    **{n: n for n in JHMDB_JOINTS if n[:2] in ("l_", "r_")},
}
JHMDB_TO_BODY = {n: JHMDB_TO_BODY[n] for n in JHMDB_JOINTS}
#: Body point index of each JHMDB joint: ``body[:, JHMDB_BODY_INDEX]`` lines up with JHMDB.
JHMDB_BODY_INDEX: tuple[int, ...] = tuple(JOINT_INDEX[JHMDB_TO_BODY[n]] for n in JHMDB_JOINTS)


@dataclass(frozen=True, eq=False)
class Keypoints2D:
    """2D body points of a video, from a detector.

    Attributes:
        points: ``(T, 20, 2)`` float32 pixels ``(u, v)`` in :data:`JOINT_NAMES` order; NaN in
            frames where nothing was detected.
        confidence: ``(T, 20)`` float32 in ``[0, 1]``; 0 where nothing was detected.
        width, height: the video's frame size in pixels; ``None`` where the file does not say
            (COCO and OpenPose keypoint files).
        fps: frames per second; ``None`` where the file does not say.
        source: the file it came from.
        video: the video's file name, as the file states it (``None`` if it does not).

    The arrays are read-only.
    """

    points: np.ndarray
    confidence: np.ndarray
    width: int | None
    height: int | None
    fps: float | None
    source: str
    video: str | None = None

    @property
    def num_frames(self) -> int:
        return int(self.points.shape[0])

    @property
    def image_size(self) -> tuple[int, int] | None:
        """``(height, width)``, as :func:`motionprior.tracker.init.read_init` takes it; ``None``
        where unknown."""
        return None if self.width is None or self.height is None else (self.height, self.width)


def mediapipe_to_body(landmarks) -> tuple[np.ndarray, np.ndarray]:
    """Map MediaPipe Pose landmarks onto the 20 body points (table in the module docstring).

    Args:
        landmarks: ``(T, 33, 3)`` ``[u_px, v_px, visibility]`` per landmark, in
            :data:`MEDIAPIPE_LANDMARKS` order. Undetected frames are NaN; a list whose items
            are ``None`` (no person) or ``33 x 3`` nested lists is accepted as well.

    Returns:
        ``points`` ``(T, 20, 2)`` float32 pixels, NaN where any landmark used is NaN; and
        ``confidence`` ``(T, 20)`` float32 in ``[0, 1]``, the smallest visibility among the
        landmarks averaged into each point (0 where the point is NaN).

    Example:
        >>> import numpy as np
        >>> points, conf = mediapipe_to_body([None, np.ones((33, 3))])
        >>> points.shape, bool(np.isnan(points[0]).all()), conf[1].tolist() == [1.0] * 20
        ((2, 20, 2), True, True)
    """
    return landmarks_to_body(_as_landmark_array(landmarks), _MP_WEIGHTS)


def _as_landmark_array(landmarks) -> np.ndarray:
    if isinstance(landmarks, np.ndarray):
        lm = landmarks.astype(np.float64)
    else:
        frames = list(landmarks)
        lm = np.full((len(frames), len(MEDIAPIPE_LANDMARKS), 3), np.nan)
        for t, f in enumerate(frames):
            if f is None:
                continue
            a = np.asarray(f, dtype=np.float64)
            if a.shape != lm.shape[1:]:
                raise MotionPriorError(
                    f"mediapipe_to_body: frame {t} must be None or 33 x 3 "
                    f"[u_px, v_px, visibility]; got shape {a.shape}"
                )
            lm[t] = a
    if lm.ndim != 3 or lm.shape[1:] != (len(MEDIAPIPE_LANDMARKS), 3):
        raise MotionPriorError(
            f"mediapipe_to_body: landmarks must have shape (T, 33, 3); got {tuple(lm.shape)}"
        )
    return lm


def read_json(path: Path):
    """A JSON file's content; a missing, non-JSON or non-UTF-8 file is a clear error."""
    if not path.is_file():
        raise MotionPriorError(f"{path}: no such file")
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except json.JSONDecodeError as exc:
        raise MotionPriorError(f"{path}: not valid JSON ({exc})") from exc
    except UnicodeDecodeError as exc:
        raise MotionPriorError(f"{path}: not a UTF-8 text file ({exc})") from exc


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def load_mediapipe_json(path: str | os.PathLike) -> Keypoints2D:
    """Read a MediaPipe Pose output file and map it onto the 20 body points.

    The file is a JSON object with keys ``width``, ``height``, ``fps``, ``n_frames``,
    ``frames`` (per frame ``null`` or 33 ``[u_px, v_px, visibility]``) and optionally
    ``landmark_names`` (must then be :data:`MEDIAPIPE_LANDMARKS`), ``video`` and ``NOTE``.

    Returns:
        a :class:`Keypoints2D`; ``points`` ``(T, 20, 2)`` pixels, ``confidence`` ``(T, 20)``.

    Example:
        >>> import os
        >>> kp = load_mediapipe_json(os.environ["MOTIONPRIOR_DATA"] +   # doctest: +SKIP
        ...     "/video/taiji/pseudo_labels/taiji.mediapipe_pose_full.json")
        >>> kp.points.shape, kp.width, kp.height                        # doctest: +SKIP
        ((412, 20, 2), 1280, 720)
    """
    path = Path(path)
    return _mediapipe_from_json(read_json(path), path)


def _mediapipe_from_json(data, path: Path) -> Keypoints2D:
    if not isinstance(data, dict):
        raise MotionPriorError(
            f"{path}: expected a JSON object with keys width, height, fps, n_frames, frames; "
            f"got a {type(data).__name__}"
        )
    missing = [k for k in ("width", "height", "fps", "frames") if k not in data]
    if missing:
        raise MotionPriorError(f"{path}: missing key(s) {missing}; a MediaPipe pose file has "
                               "width, height, fps, n_frames, frames")
    for key in ("width", "height"):
        v = data[key]
        if not (isinstance(v, int) and not isinstance(v, bool) and v > 0):
            raise MotionPriorError(f"{path}: '{key}' must be a positive integer (pixels); got {v!r}")
    fps = data["fps"]
    if not (_is_number(fps) and math.isfinite(fps) and fps > 0):
        raise MotionPriorError(f"{path}: 'fps' must be a positive number; got {fps!r}")
    names = data.get("landmark_names")
    if names is not None and tuple(names) != MEDIAPIPE_LANDMARKS:
        raise MotionPriorError(
            f"{path}: 'landmark_names' must be MediaPipe Pose's 33 names in order "
            f"{list(MEDIAPIPE_LANDMARKS)}; got {names!r}"
        )
    frames = data["frames"]
    if not isinstance(frames, list):
        raise MotionPriorError(f"{path}: 'frames' must be a list; got a {type(frames).__name__}")
    n = data.get("n_frames", len(frames))
    if n != len(frames):
        raise MotionPriorError(f"{path}: 'n_frames' says {n!r} but 'frames' holds {len(frames)}")
    lm = np.full((len(frames), len(MEDIAPIPE_LANDMARKS), 3), np.nan)
    for t, f in enumerate(frames):
        if f is None:
            continue
        try:
            a = np.asarray(f, dtype=np.float64)
        except (TypeError, ValueError):
            a = None
        if a is None or a.shape != lm.shape[1:]:
            got = "non-numeric values" if a is None else f"shape {a.shape}"
            raise MotionPriorError(
                f"{path}, frame {t}: expected null or 33 x [u_px, v_px, visibility]; got {got}"
            )
        lm[t] = a
    points, conf = mediapipe_to_body(lm)
    points.setflags(write=False)
    conf.setflags(write=False)
    video = data.get("video")
    return Keypoints2D(points, conf, int(data["width"]), int(data["height"]), float(fps), str(path),
                       video if isinstance(video, str) else None)


def points_json(points: np.ndarray, confidence: np.ndarray, frames, image_size, fps: float, **extra) -> dict:
    """The JSON document of motionprior's own 2D points file, which :func:`load_points_json` reads.

    Args:
        points: ``(T, J, 2)`` pixels (non-finite: missing, written as ``null``).
        confidence: ``(T, J)`` in [0, 1].
        frames: ``(T,)`` the video frame of every row.
        image_size: ``(H, W)`` pixels.
        fps: frame rate.
        extra: more top-level keys (e.g. ``detector``).

    Example:
        >>> doc = points_json(np.zeros((1, 20, 2)), np.ones((1, 20)), [4], (240, 320), 30.0)
        >>> doc["image_size"], doc["frames"][0]["frame"], len(doc["frames"][0]["points"])
        ([240, 320], 4, 20)
    """
    rows = [{"frame": int(t), "points": np.where(np.isfinite(p), np.round(p, 3), None).tolist(),
             "confidence": np.round(c, 3).tolist()} for t, p, c in zip(frames, points, confidence)]
    return {"joint_names": list(JOINT_NAMES), "image_size": [int(v) for v in image_size], "fps": float(fps),
            **extra, "frames": rows}


def load_points_json(path: str | os.PathLike) -> Keypoints2D:
    """Read motionprior's own 2D points file: ``detections.json`` of ``motionprior detect`` or
    ``track.json`` of :meth:`~motionprior.tracker.Track.save`.

    The file is a JSON object with ``joint_names`` (:data:`JOINT_NAMES`), ``image_size``
    ``[H, W]``, ``fps`` and ``frames``, a list of ``{"frame": t, "points": 20 x [u, v] (null
    for missing), "confidence": 20 numbers}``. Frames it does not list are missing.

    Returns:
        a :class:`Keypoints2D` with one row per video frame, up to the last listed one.
    """
    path = Path(path)
    return _points_from_json(read_json(path), path)


def _points_from_json(data, path: Path) -> Keypoints2D:
    need = ("joint_names", "image_size", "fps", "frames")
    if not isinstance(data, dict) or any(k not in data for k in need):
        raise MotionPriorError(f"{path}: expected a JSON object with keys {list(need)} (motionprior's 2D points)")
    if tuple(data["joint_names"]) != JOINT_NAMES:
        raise MotionPriorError(f"{path}: 'joint_names' must be motionprior's 20 body points {list(JOINT_NAMES)}; "
                               f"got {data['joint_names']!r}")
    size = data["image_size"]
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and v > 0 for v in size)):
        raise MotionPriorError(f"{path}: 'image_size' must be [height, width] in pixels; got {size!r}")
    fps = data["fps"]
    if not (_is_number(fps) and math.isfinite(fps) and fps > 0):
        raise MotionPriorError(f"{path}: 'fps' must be a positive number; got {fps!r}")
    rows = data["frames"]
    if not isinstance(rows, list) or not rows:
        raise MotionPriorError(f"{path}: 'frames' must be a non-empty list")
    parsed = []
    for i, row in enumerate(rows):
        try:
            t = row["frame"]
            pts = np.array([[np.nan, np.nan] if q is None else q for q in row["points"]], dtype=np.float64)
            conf = np.asarray(row.get("confidence", [1.0] * NUM_JOINTS), dtype=np.float64)
        except (TypeError, KeyError, ValueError) as exc:
            raise MotionPriorError(f"{path}, frames[{i}]: expected {{'frame', 'points', 'confidence'}}; {exc}") from exc
        if not (isinstance(t, int) and t >= 0) or pts.shape != (NUM_JOINTS, 2) or conf.shape != (NUM_JOINTS,):
            raise MotionPriorError(f"{path}, frames[{i}]: expected a frame index >= 0, 20 x [u, v] points and 20 "
                                   f"confidences; got frame {t!r}, points {pts.shape}, confidence {conf.shape}")
        parsed.append((t, pts, conf))
    T = max(t for t, _, _ in parsed) + 1
    points = np.full((T, NUM_JOINTS, 2), np.nan, np.float32)
    confidence = np.zeros((T, NUM_JOINTS), np.float32)
    for t, pts, conf in parsed:
        ok = np.isfinite(pts).all(-1)
        points[t] = np.where(ok[:, None], pts, np.nan)
        confidence[t] = np.where(ok, np.clip(np.nan_to_num(conf), 0, 1), 0)
    points.setflags(write=False)
    confidence.setflags(write=False)
    return Keypoints2D(points, confidence, int(size[1]), int(size[0]), float(fps), str(path))


def load_keypoints_json(path: str | os.PathLike) -> Keypoints2D:
    """A 2D points file of either kind: MediaPipe Pose output (:func:`load_mediapipe_json`) or
    motionprior's own (:func:`load_points_json`), told apart by its ``joint_names`` key."""
    path = Path(path)
    return keypoints_from_json(read_json(path), path)


def keypoints_from_json(data, path: Path) -> Keypoints2D:
    """:func:`load_keypoints_json` of a file's content ``data`` (read from ``path``)."""
    if isinstance(data, dict) and "joint_names" in data:
        return _points_from_json(data, path)
    return _mediapipe_from_json(data, path)


def load_jhmdb_joints(path: str | os.PathLike) -> np.ndarray:
    """Read JHMDB ground-truth image joints.

    Args:
        path: ``joint_positions.yaml`` (OpenCV FileStorage: ``numFrames`` and 2 x 15 matrices
            ``frame_1`` .. ``frame_N``, rows x and y), ``joint_positions.mat`` (key ``pos_img``,
            2 x 15 x N; needs scipy), or the folder holding either (the YAML is preferred).

    Returns:
        ``(T, 15, 2)`` float32 pixels ``(u, v)`` in :data:`JHMDB_JOINTS` order. The annotations
        lie on a half-pixel grid; their 0/1-based origin is undocumented (<= 1 px ambiguity).

    Example:
        >>> import os
        >>> gt = load_jhmdb_joints(os.environ["MOTIONPRIOR_DATA"] +     # doctest: +SKIP
        ...     "/video/jhmdb_goalkeeping")
        >>> gt.shape                                                    # doctest: +SKIP
        (40, 15, 2)
    """
    path = Path(path)
    if path.is_dir():
        for name in ("joint_positions.yaml", "joint_positions.mat"):
            if (path / name).is_file():
                path = path / name
                break
        else:
            raise MotionPriorError(f"{path}: folder has neither joint_positions.yaml nor joint_positions.mat")
    if not path.is_file():
        raise MotionPriorError(f"{path}: no such file")
    if path.suffix.lower() == ".mat":
        joints = _read_jhmdb_mat(path)
    else:
        joints = _read_jhmdb_yaml(path)
    if not np.isfinite(joints).all():
        raise MotionPriorError(f"{path}: joint positions hold NaN or inf")
    return joints


def _read_jhmdb_yaml(path: Path) -> np.ndarray:
    import cv2

    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise MotionPriorError(f"{path}: not an OpenCV FileStorage YAML ({exc})") from exc
    try:
        if not fs.isOpened():
            raise MotionPriorError(f"{path}: OpenCV could not open it as a FileStorage YAML")
        node = fs.getNode("numFrames")
        if node.empty() or not (node.isReal() or node.isInt()):
            raise MotionPriorError(f"{path}: expected a numeric 'numFrames' entry")
        n = int(node.real())
        prefix = fs.getNode("framePrefix")
        prefix = prefix.string() if not prefix.empty() and prefix.isString() else "frame"
        frames = []
        for i in range(1, n + 1):
            m = fs.getNode(f"{prefix}_{i}")
            try:
                mat = m.mat() if m.isMap() else None
            except cv2.error:
                mat = None
            if mat is None or mat.shape != (2, len(JHMDB_JOINTS)):
                got = "nothing" if mat is None else f"shape {mat.shape}"
                raise MotionPriorError(
                    f"{path}: '{prefix}_{i}' must be a 2 x {len(JHMDB_JOINTS)} matrix "
                    f"(numFrames = {n}); got {got}"
                )
            frames.append(mat.T)
    finally:
        fs.release()
    if not frames:
        raise MotionPriorError(f"{path}: numFrames is {n}; expected at least one frame")
    return np.stack(frames).astype(np.float32)


def _read_jhmdb_mat(path: Path) -> np.ndarray:
    try:
        from scipy.io import loadmat
    except ImportError as exc:
        raise MotionPriorError(
            f"{path}: reading .mat needs scipy; pass joint_positions.yaml (or its folder) instead"
        ) from exc
    try:
        pos = loadmat(str(path)).get("pos_img")
    except Exception as exc:  # scipy raises assorted errors for corrupt files
        raise MotionPriorError(f"{path}: not a readable MATLAB file ({exc})") from exc
    if pos is None or pos.ndim != 3 or pos.shape[:2] != (2, len(JHMDB_JOINTS)):
        got = "no pos_img" if pos is None else f"pos_img of shape {pos.shape}"
        raise MotionPriorError(f"{path}: expected pos_img of shape (2, 15, T); got {got}")
    return np.transpose(pos, (2, 1, 0)).astype(np.float32)


def jhmdb_to_body(joints: np.ndarray) -> np.ndarray:
    """Place JHMDB joints at their body points (:data:`JHMDB_TO_BODY`).

    Args:
        joints: ``(T, 15, 2)`` pixels in :data:`JHMDB_JOINTS` order.

    Returns:
        ``(T, 20, 2)`` float32 pixels; pelvis, hands and toes are NaN.

    Example:
        >>> import numpy as np
        >>> body = jhmdb_to_body(np.zeros((3, 15, 2)))
        >>> body.shape, int(np.isnan(body[0, :, 0]).sum())
        ((3, 20, 2), 5)
    """
    joints = np.asarray(joints)
    if joints.ndim != 3 or joints.shape[1:] != (len(JHMDB_JOINTS), 2):
        raise MotionPriorError(f"jhmdb_to_body: joints must have shape (T, 15, 2); got {joints.shape}")
    body = np.full((joints.shape[0], NUM_JOINTS, 2), np.nan, np.float32)
    body[:, list(JHMDB_BODY_INDEX)] = joints
    return body
