"""Other detectors' 2D keypoint files, read onto the 20 body points.

How each layout's keypoints become body points, and what the points a layout lacks cost, is in
:mod:`motionprior.io.keypoint_layouts`. Pixels are the video's own, ``u`` right, ``v`` down.

File formats read by :func:`load_keypoints` (and :func:`load_people`):

- COCO keypoint **results**: a list of ``{"image_id", "keypoints": [u, v, score] * L,
  "score"}`` with ``L`` = 17, 26 (Halpe), 133 (COCO-WholeBody) or 136 (Halpe-136). This is
  also **AlphaPose**'s ``alphapose-results.json``, whose ``image_id`` is a file name: its frame
  is the last number in the name (``"12.jpg"`` is frame 12). A COCO **annotation** file
  (``{"images", "annotations"}``; ``v`` flags 0 / 1 / 2, where 0 is "not labelled" and becomes
  missing) is read too. Frame ``t`` is image id ``first_image_id + t``. By default that is the
  smallest image id in the file (so a file whose first frames have no person must say where it
  starts), except for names that are a bare number (``"0.jpg"``, AlphaPose's names of a video's
  frames, which it leaves out where nobody is found): those start at 0.
- **MMPose** predictions (``--save-predictions``, ``MMPoseInferencer(pred_out_dir=...)``): a
  list of ``{"frame_id", "instances": [{"keypoints": [[u, v], ...], "keypoint_scores"}]}``,
  optionally inside ``{"meta_info", "instance_info"}``. Frame ``t`` is ``frame_id`` minus the
  smallest in the file.
- **OpenPose** ``--write_json`` output: one ``{"people": [{"pose_keypoints_2d": [...]}]}`` file
  per frame, named ``..._<frame number>_keypoints.json``; pass the folder (or one file). Points
  at ``(0, 0)`` with confidence 0 are OpenPose's "not detected". With ``--hand``, the
  ``hand_left_keypoints_2d`` / ``hand_right_keypoints_2d`` give the hands.
- **VideoPose3D** ``.npz``: the dataset file of ``prepare_data_2d_custom.py``
  (``positions_2d`` and ``metadata``, COCO layout; ``entry`` names the video where it holds
  several) or of its Human3.6M detections (``data_2d_h36m_cpn_ft_h36m_dbb.npz`` and the like,
  layout ``h36m``; ``entry`` is ``"S9/Walking 1/0"``: subject, action, camera index), or the
  per-video file of ``infer_video_d2.py`` (Detectron2's ``boxes`` and ``keypoints``; their
  keypoint scores are a heatmap's peak, not a probability, so every detected point counts in
  full). Their pickled members are read without running code
  (:mod:`motionprior.io.pickled_npz`).
- A **numpy array** ``.npy`` of one person's keypoints ``(T, L, 2 | 3)`` (pixels, then
  optionally a confidence; NaN or confidence 0 where missing) in any layout of
  :mod:`motionprior.io.keypoint_layouts`, named by ``layout`` where the count does not tell
  (17: ``"coco"`` or ``"h36m"``).
- Where a frame holds several people, :func:`load_keypoints` follows the first frame's most
  confident one (or, with ``box`` and ``frame``, the one of that frame with the most keypoints
  in the box, forward and backward from there), and :func:`load_people` follows every one; how
  a person is matched from frame to frame is in :mod:`motionprior.io.people`.

Example:
    >>> import json, tempfile, os
    >>> kp = [0.0] * 51; kp[11 * 3: 13 * 3] = [110, 200, 0.9, 90, 200, 0.8]   # the hips
    >>> p = os.path.join(tempfile.mkdtemp(), "alphapose-results.json")
    >>> json.dump([{"image_id": "0.jpg", "keypoints": kp, "score": 0.9}], open(p, "w"))
    >>> load_keypoints(p, fps=25).points[0, 0].tolist()                       # the pelvis
    [100.0, 200.0]
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import MotionPriorError
from .keypoint_layouts import (COCO_KEYPOINTS, LAYOUTS, OPENPOSE_BODY25, OPENPOSE_COCO18, coco_to_body,
                               keypoint_array, keypoints_to_body, openpose_to_body)
from .keypoint_readers import coco_people, is_mmpose, kind, mmpose_people, openpose_people, videopose3d_people
from .keypoints2d import Keypoints2D, keypoints_from_json, read_json
from .people import (box_start, first_start, follow_from_box, follow_person, follow_track_id, has_track_ids,
                     id_tracks, person_tracks)

__all__ = ["COCO_KEYPOINTS", "OPENPOSE_BODY25", "OPENPOSE_COCO18", "coco_to_body", "load_keypoints", "load_people",
           "openpose_to_body"]


def _stack(chosen: list[np.ndarray | None], count: int) -> np.ndarray:
    kp = np.full((len(chosen), count, 3), np.nan)
    for t, c in enumerate(chosen):
        if c is not None:
            kp[t] = c
    return kp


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
                   first_image_id: int | None = None, box=None, frame: int = 0, entry: str | None = None,
                   track_ids: bool = True, layout: str | None = None) -> Keypoints2D:
    """Read 2D keypoints of any supported kind onto the 20 body points.

    Args:
        path: motionprior's ``detections.json`` / ``track.json``, a MediaPipe Pose JSON, a COCO
            keypoints JSON (results list, AlphaPose's results, or an annotation file), MMPose
            predictions, OpenPose output (a folder of per-frame ``*_keypoints.json`` files, or
            one of them), or a VideoPose3D ``.npz`` (formats in the module docstring).
        image_size: ``(height, width)`` pixels, for formats that do not store it (a file that
            does must agree).
        fps: frames per second, likewise.
        first_image_id: COCO only: the image id (or AlphaPose frame number) of frame 0
            (default: the smallest in the file; 0 for AlphaPose's ``"<t>.jpg"`` names).
        box, frame: for files with several people: ``(x0, y0, x1, y1)`` pixels; the person
            followed (forward and backward) is the one of frame ``frame`` with the most
            keypoints inside it. By default, the first frame's most confident.
        entry: VideoPose3D dataset files: the video to read (default: the only one).
        track_ids: where the detector tracked the people itself (AlphaPose's ``idx`` with
            ``--pose_track``, MMPose's ``track_id``, OpenPose's ``person_id``), follow the
            chosen person's id rather than the nearest person
            (:func:`~motionprior.io.people.has_track_ids`).
        layout: ``.npy`` arrays only: their keypoint order, a key of
            :data:`~motionprior.io.keypoint_layouts.LAYOUTS` (needed for 17 keypoints: ``"coco"``
            or ``"h36m"``; other counts have one layout each).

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
    src = _source(path, image_size, first_image_id, entry, layout)
    if not isinstance(src, _People):
        if box is not None:
            raise MotionPriorError(f"{path}: box picks one of several people; this file holds one person per frame")
        return _single(src, path, image_size, fps)
    if track_ids and has_track_ids(src.people):
        start = first_start(src.people) if box is None else box_start(src.people, frame, box, str(path))
        chosen = follow_track_id(src.people, start)
    else:
        chosen = follow_person(src.people) if box is None else follow_from_box(src.people, frame, box, str(path))
    return _given(*src.to_body(_stack(chosen, src.count)), src.size, fps, str(path))


def load_people(path: str | os.PathLike, image_size: tuple[int, int] | None = None, fps: float | None = None,
                first_image_id: int | None = None, min_frames: int = 11, entry: str | None = None,
                track_ids: bool = True, layout: str | None = None) -> list[Keypoints2D]:
    """Every person of a multi-person keypoints file (COCO, AlphaPose, MMPose, OpenPose,
    Detectron2), each followed through the frames (:func:`~motionprior.io.people.person_tracks`,
    or the detector's own track ids: :func:`~motionprior.io.people.id_tracks`).

    Args:
        path, image_size, fps, first_image_id, entry, track_ids, layout: as for :func:`load_keypoints`.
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
    src = _source(path, image_size, first_image_id, entry, layout)
    if not isinstance(src, _People):
        return [_single(src, path, image_size, fps)]
    tracks = id_tracks if track_ids and has_track_ids(src.people) else person_tracks
    return [_given(*src.to_body(_stack(tr, src.count)), src.size, fps, f"{path} (person {k})")
            for k, tr in enumerate(tracks(src.people, min_frames))]


@dataclass(frozen=True)
class _People:
    """A multi-person file: the people of every frame, how their keypoints map onto the body
    points, how many keypoints each has, and the image size ``(H, W)`` or ``None``."""

    people: list
    to_body: Callable
    count: int
    size: tuple[int, int] | None


#: The layout of a ``.npy`` array with this many keypoints, where only one has that many (17
#: are COCO's or Human3.6M's: the caller must say which).
_ARRAY_LAYOUTS = {len(names): name for name, names in LAYOUTS.items() if len(names) != 17}


def _array(path: Path, layout: str | None) -> _People:
    """A ``.npy`` array ``(T, L, 2 | 3)`` (or ``(L, 2 | 3)``) of one person's keypoints in
    ``layout`` (:data:`~motionprior.io.keypoint_layouts.LAYOUTS`; by default the one layout with
    ``L`` keypoints)."""
    try:
        kp = np.load(path, allow_pickle=False)
        kp = np.asarray(kp, dtype=np.float64)
    except (ValueError, TypeError, OSError) as e:
        raise MotionPriorError(f"{path}: not a numeric numpy array file ({e})") from None
    shape = kp.shape
    kp = kp[None] if kp.ndim == 2 else kp
    if kp.ndim != 3 or kp.shape[2] not in (2, 3):
        raise MotionPriorError(f"{path}: a keypoints array must be (T, L, 2) or (T, L, 3) [u_px, v_px, confidence]; "
                               f"got {shape}")
    L = kp.shape[1]
    if layout is None:
        if L == 17:
            raise MotionPriorError(f"{path}: 17 keypoints are in COCO's or Human3.6M's order; say which with "
                                   "layout='coco' or layout='h36m' (motionprior lift --layout)")
        if L not in _ARRAY_LAYOUTS:
            raise MotionPriorError(f"{path}: no layout has {L} keypoints; the layouts have "
                                   f"{sorted({len(n) for n in LAYOUTS.values()})}")
        layout = _ARRAY_LAYOUTS[L]
    if layout not in LAYOUTS:
        raise MotionPriorError(f"{path}: unknown keypoint layout {layout!r}; expected one of {sorted(LAYOUTS)}")
    if L != len(LAYOUTS[layout]):
        raise MotionPriorError(f"{path}: layout {layout!r} has {len(LAYOUTS[layout])} keypoints; the array has {L}")
    kp = keypoint_array(kp, (L,), str(path))
    kp[~np.isfinite(kp).all(-1) | (kp[..., 2] <= 0)] = np.nan
    return _People([[(k, 1.0, None)] for k in kp], partial(keypoints_to_body, layout=layout), L, None)


def _source(path: Path, image_size, first_image_id, entry, layout=None):
    """:class:`_People` of a multi-person file (or OpenPose folder), else the file's JSON content."""
    if entry is not None and path.suffix.lower() != ".npz":
        raise MotionPriorError(f"{path}: entry names a video of a VideoPose3D .npz file")
    if layout is not None and path.suffix.lower() != ".npy":
        raise MotionPriorError(f"{path}: layout names the keypoint order of a .npy array; the other files say theirs")
    if path.is_dir():
        files = sorted(path.glob("*_keypoints.json")) or sorted(path.glob("*.json"))
        if not files:
            raise MotionPriorError(f"{path}: a keypoints folder must hold OpenPose *_keypoints.json files; found none")
        return _openpose(files, [read_json(f) for f in files], image_size)
    if not path.is_file():
        raise MotionPriorError(f"{path}: no such file or folder")
    if path.suffix.lower() == ".npy":
        return _array(path, layout)
    if path.suffix.lower() == ".npz":
        people, layout, size = videopose3d_people(path, entry)
        return _People(people, partial(keypoints_to_body, layout=layout), len(LAYOUTS[layout]),
                       _agree(size, image_size, path))
    data = read_json(path)
    if isinstance(data, dict) and "people" in data:
        return _openpose([path], [data], image_size)
    if is_mmpose(data):
        people, count = mmpose_people(data, path)
        return _People(people, coco_to_body, count, image_size)
    if isinstance(data, list) or (isinstance(data, dict) and "annotations" in data):
        people, count, size = coco_people(data, path, first_image_id)
        return _People(people, coco_to_body, count, _agree(size, image_size, path))
    return data


def _agree(size, image_size, path: Path):
    """The image size a file states (or the caller's, where it states none); they must agree."""
    if size is not None and image_size is not None and size != image_size:
        raise MotionPriorError(f"{path}: its images are {size[1]}x{size[0]} px, but image_size says "
                               f"{image_size[1]}x{image_size[0]}")
    return image_size or size


def _openpose(files: list[Path], docs: list, image_size) -> _People:
    people, count = openpose_people(files, docs)
    return _People(people, openpose_to_body, count, image_size)


def _single(data, path: Path, image_size, fps) -> Keypoints2D:
    """A one-person file (motionprior's points or MediaPipe) from its content ``data``, checked
    against the caller's ``image_size`` and ``fps``."""
    if not (isinstance(data, dict) and ("joint_names" in data or "frames" in data)):
        raise MotionPriorError(
            f"{path}: not a keypoints file this reads; expected motionprior's points (joint_names, frames), "
            "MediaPipe Pose (width, height, fps, frames), COCO or AlphaPose keypoints (a list of results, or images "
            f"and annotations), MMPose predictions (instances) or OpenPose (people); got {kind(data)}")
    kp = keypoints_from_json(data, path)
    if image_size is not None and kp.image_size != image_size:
        raise MotionPriorError(f"{path}: the file is for {kp.width}x{kp.height} px frames, but image_size says "
                               f"{image_size[1]}x{image_size[0]}")
    if fps is not None and abs(kp.fps - fps) > 1e-3:
        raise MotionPriorError(f"{path}: the file says {kp.fps:g} frames/s, but fps says {fps:g}")
    return kp


def _given(points, confidence, image_size, fps, source) -> Keypoints2D:
    points.setflags(write=False)
    confidence.setflags(write=False)
    h, w = (None, None) if image_size is None else image_size
    return Keypoints2D(points, confidence, w, h, fps, source)
