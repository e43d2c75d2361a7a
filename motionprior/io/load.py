"""``load_motion``: one entry point for every motion format, and folder loading."""

from __future__ import annotations

import fnmatch
import os
import re
import sys
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Iterable, Literal

import numpy as np
import yaml

from ..errors import MotionFormatError, MotionPriorError
from ..motion import DEFAULT_FPS, Motion
from ..skeleton import JOINT_NAMES
from .rig import JointTracks, RigMap, apply_rig, detect_rig, load_rig

#: File suffixes :func:`load_motion` reads.
MOTION_SUFFIXES = (".bvh", ".amc", ".c3d", ".npz")


@dataclass(frozen=True)
class Override:
    """A per-file correction: ``match`` is an fnmatch glob on the file's POSIX path."""

    match: str
    fps: float | None = None
    drop_first: int | None = None
    rig: str | None = None


def builtin_overrides() -> list[Override]:
    """The corrections shipped in ``motionprior/io/overrides.yaml``."""
    text = resources.files("motionprior.io").joinpath("overrides.yaml").read_text()
    return [Override(**entry) for entry in yaml.safe_load(text) or []]


def _matching_override(path: Path, overrides: Iterable[Override]) -> Override | None:
    posix = path.resolve().as_posix()
    found = None
    for ov in overrides:
        if fnmatch.fnmatch(posix, ov.match) or fnmatch.fnmatch(path.as_posix(), ov.match):
            found = ov
    return found


def subject_of(path: Path) -> str:
    """Performer id from a CMU-style name (``07_01.bvh``, ``007_01.bvh`` → ``"7"``), else the
    parent folder's name (DAZ's ``salsa/NN.bvh`` → ``"salsa"``, keeping both partners together)."""
    m = re.match(r"^(\d+)_", path.stem)
    if m:
        return str(int(m.group(1)))
    m = re.match(r"^([A-Za-z]+_[A-Za-z]+)_", path.stem)  # HDM05: HDM_dg_...
    if m:
        return m.group(1)
    return path.parent.name or path.stem


def reference_pose_frames(joints: np.ndarray) -> int:
    """How many leading frames are a reference (T-) pose and the blend out of it.

    Args:
        joints: ``(T, J, 3)`` metres.

    The first frame counts when the pose jumps by over 10 cm and over 10x the median frame step
    to the next one, which real motion never does at mocap rates. Some exporters then blend
    into the take over a few frames (DAZ: about 4); those count while the step stays above the
    take's own 99th-percentile step (and 3 cm).
    """
    if joints.shape[0] < 3:
        return 0
    step = np.linalg.norm(np.diff(joints, axis=0), axis=-1).max(axis=-1)  # (T-1,)
    typical = float(np.median(step))
    if step[0] <= max(0.10, 10.0 * typical):
        return 0
    n = 1
    limit = min(len(step) - 1, 30)  # a blend-in longer than 30 frames is motion, not a blend
    rest = step[limit:] if len(step) > 2 * limit else step[1:]
    fast = max(0.03, float(np.percentile(rest, 99)))
    while n < limit and step[n] > fast:
        n += 1
    return n


def _read_tracks(path: Path) -> JointTracks:
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        from .bvh import read_bvh

        return read_bvh(path)
    if suffix == ".amc":
        from .asf_amc import read_asf_amc

        return read_asf_amc(path)
    if suffix == ".c3d":
        from .c3d import read_c3d

        return read_c3d(path)
    raise MotionPriorError(
        f"{path}: unsupported file type {suffix!r}; expected one of {list(MOTION_SUFFIXES)} or a folder"
    )


def _load_npz(path: Path) -> Motion:
    try:
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z or str(z["format"]) != "motionprior.motion":
                raise MotionFormatError(path, "not a motion .npz written by motionprior (no 'format' key)")
            if int(z["version"]) != 1:
                raise MotionFormatError(path, f"unsupported motion .npz version {int(z['version'])}; expected 1")
            names = tuple(str(n) for n in z["joint_names"])
            if names != JOINT_NAMES:
                raise MotionFormatError(path, f"joint names {names} differ from motionprior.JOINT_NAMES")
            return Motion(z["joints"], fps=float(z["fps"]), source=str(z["source"]) or str(path),
                          subject=str(z["subject"]), name=str(z["name"]))
    except (OSError, ValueError, KeyError) as exc:
        if isinstance(exc, MotionPriorError):
            raise
        raise MotionFormatError(path, f"cannot read .npz: {exc}") from exc


def load_motion(
    path: str | os.PathLike,
    rig: str | os.PathLike | RigMap | None = None,
    fps: float | Literal["native"] | None = None,
    *,
    source_fps: float | None = None,
    drop_reference: bool | int = True,
    overrides: Iterable[Override] | None = None,
    on_error: Literal["raise", "warn"] = "raise",
    progress: bool = True,
) -> Motion | list[Motion]:
    """Load motion capture as 20 body points in metres, Y up.

    Args:
        path: a ``.bvh``, ``.amc`` (its ``.asf`` found beside it), ``.c3d`` or motionprior
            ``.npz`` file; or a folder, loaded recursively (returns a list).
        rig: a built-in rig name (see :func:`motionprior.io.builtin_rigs`) or the path of a rig
            YAML joint map; ``None`` detects the rig from the file's joint names.
        fps: frame rate to resample to; ``None`` means :data:`DEFAULT_FPS` (30), ``"native"``
            keeps the file's rate.
        source_fps: the file's true frame rate when its header is wrong (beats overrides).
        drop_reference: drop a leading reference/T-pose frame when detected (``True``), never
            (``False``), or drop exactly this many leading frames (an int).
        overrides: per-file corrections; ``None`` uses the built-in ones.
        on_error: for folders, ``"raise"`` stops at the first bad file, ``"warn"`` skips it
            with a warning.
        progress: show a progress bar on stderr when loading a folder.

    Returns:
        a :class:`Motion` with ``joints`` ``(T, 20, 3)``, or a list of them for a folder.

    Example:
        >>> import motionprior as mp, os
        >>> root = os.environ.get("MOTIONPRIOR_DATA", "../shared")
        >>> m = mp.load_motion(f"{root}/mocap/cmu/original/bvh11/131_01.bvh")  # doctest: +SKIP
        >>> m.joints.shape[1:], m.fps  # doctest: +SKIP
        ((20, 3), 30.0)
    """
    path = Path(path)
    if on_error not in ("raise", "warn"):
        raise MotionPriorError(f"on_error must be 'raise' or 'warn'; got {on_error!r}")
    if not path.exists():
        raise MotionPriorError(f"{path}: no such file or folder")
    overrides = builtin_overrides() if overrides is None else list(overrides)
    if path.is_dir():
        return _load_folder(path, rig, fps, source_fps=source_fps, drop_reference=drop_reference,
                            overrides=overrides, on_error=on_error, progress=progress)
    return _load_file(path, rig, fps, source_fps, drop_reference, overrides)


def _load_file(path, rig, fps, source_fps, drop_reference, overrides) -> Motion:
    target = DEFAULT_FPS if fps is None else fps
    if path.suffix.lower() == ".npz":
        motion = _load_npz(path)
        return motion if target == "native" else motion.resample(float(target))
    ov = _matching_override(path, overrides)
    tracks = _read_tracks(path)
    if rig is None and ov is not None and ov.rig is not None:
        rig = ov.rig
    rig_map = load_rig(rig) if rig is not None else detect_rig(tracks.names, str(path))
    if path.suffix.lower() == ".c3d":
        from .c3d import check_missing

        check_missing(tracks, rig_map.required_names)
    joints = apply_rig(tracks, rig_map)
    native = source_fps or (ov.fps if ov is not None and ov.fps else None) or rig_map.fps or tracks.fps
    if drop_reference is True:
        n_drop = ov.drop_first if ov is not None and ov.drop_first is not None else reference_pose_frames(joints)
    else:
        n_drop = int(drop_reference)
    joints = joints[n_drop:]
    if joints.shape[0] == 0:
        raise MotionFormatError(path, f"no frames left after dropping {n_drop} reference frame(s)")
    motion = Motion(joints, fps=float(native), source=str(path), subject=subject_of(path),
                    name=path.stem, meta={"rig": rig_map.name, "dropped_frames": n_drop,
                                          "native_fps": float(native)})
    return motion if target == "native" else motion.resample(float(target))


def find_motion_files(folder: Path) -> list[Path]:
    """Motion files under ``folder``, sorted; an ``.asf`` is read with its ``.amc``."""
    return sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in MOTION_SUFFIXES)


def _progress(items: list, desc: str, enabled: bool) -> Iterable:
    if not enabled:
        return items
    try:
        from tqdm import tqdm

        return tqdm(items, desc=desc, unit="file", file=sys.stderr)
    except ImportError:  # tqdm is optional
        return items


def _load_folder(folder, rig, fps, *, source_fps, drop_reference, overrides, on_error, progress):
    files = find_motion_files(folder)
    if not files:
        raise MotionPriorError(f"{folder}: no motion files ({', '.join(MOTION_SUFFIXES)}) found")
    motions: list[Motion] = []
    for f in _progress(files, f"loading {folder.name}", progress):
        try:
            motions.append(_load_file(f, rig, fps, source_fps, drop_reference, overrides))
        except MotionPriorError as exc:
            if on_error == "raise":
                raise
            warnings.warn(f"skipped {f}: {exc}", stacklevel=2)
    return motions
