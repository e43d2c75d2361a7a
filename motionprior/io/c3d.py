"""C3D marker files (via the ``ezc3d`` library).

:func:`read_c3d` returns the labelled 3D points of a C3D file as
:class:`~motionprior.io.rig.JointTracks`: names are the ``POINT:LABELS`` with whitespace and
any ``subject:`` prefix removed, positions are in the file's ``POINT:UNITS`` (usually mm) and
axes (usually Z up), and fps is ``POINT:RATE``.

Missing samples (a negative residual, which ezc3d turns into NaN, or a point at exactly
``(0, 0, 0)``, which some writers use instead) become NaN; gaps up to ``max_gap_s`` seconds are
filled by linear interpolation (held constant at the ends of the take). Longer gaps stay NaN;
:func:`check_missing` raises when markers a rig needs are missing too often.

Example:
    >>> from motionprior.io.c3d import read_c3d, check_missing
    >>> tracks = read_c3d("mocap/hdm05/HDM_dg_06-03_03_120.c3d")  # doctest: +SKIP
    >>> tracks.names[3], tracks.fps, tracks.meta["units"]          # doctest: +SKIP
    ('LFHD', 120.0, 'mm')
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable

import numpy as np

from ..errors import MotionFormatError, MotionPriorError
from .rig import JointTracks

#: Longest gap, in seconds, that :func:`read_c3d` fills by linear interpolation.
DEFAULT_MAX_GAP_S = 0.2
#: Largest fraction of frames in which :func:`check_missing` lets a needed marker be missing.
DEFAULT_MAX_MISSING = 0.2


def _import_ezc3d():
    try:
        import ezc3d
    except ImportError as exc:
        raise MotionPriorError(
            "reading .c3d files needs the 'ezc3d' package (pip install ezc3d)"
        ) from exc
    return ezc3d


def _param(params: dict, group: str, name: str):
    try:
        return params[group][name]["value"]
    except (KeyError, TypeError):
        return None


def _labels(params: dict, count: int) -> list[str]:
    """``POINT:LABELS`` plus ``LABELS2``, ``LABELS3``, ... (files with over 255 points)."""
    raw = list(_param(params, "POINT", "LABELS") or [])
    n = 2
    while len(raw) < count and _param(params, "POINT", f"LABELS{n}") is not None:
        raw += list(_param(params, "POINT", f"LABELS{n}"))
        n += 1
    raw += [""] * (count - len(raw))
    return clean_labels(raw[:count])


def clean_labels(raw: Iterable[str]) -> list[str]:
    """Marker names: whitespace and a ``subject:`` prefix removed; blank ones become ``"*k"``.

    Where removing prefixes would make two names equal (two subjects), those keep the label
    as written.
    """
    raw = [str(label).strip() for label in raw]
    short = [label.rsplit(":", 1)[-1].strip() or f"*{k}" for k, label in enumerate(raw)]
    out, used = [], set()
    for k, (full, name) in enumerate(zip(raw, short)):
        if name in used:
            name = full or f"*{k}"
        if name in used:
            name = f"{name}#{k}"
        used.add(name)
        out.append(name)
    return out


def _gap_runs(missing: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` frame ranges of consecutive True values of a ``(T,)`` mask."""
    edges = np.diff(np.concatenate([[0], missing.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def fill_gaps(positions: np.ndarray, max_gap: int) -> np.ndarray:
    """Fill NaN gaps of at most ``max_gap`` frames, per marker.

    Args:
        positions: ``(T, K, 3)`` with NaN where a marker is missing (all three coordinates).
        max_gap: longest gap, in frames, to fill.

    Returns:
        ``(T, K, 3)`` copy: interior gaps linearly interpolated, gaps at the start or end held
        at the nearest sample; longer gaps, and markers never seen, stay NaN.
    """
    out = positions.copy()
    n_frames = positions.shape[0]
    missing = np.isnan(positions).any(axis=-1)
    for k in np.flatnonzero(missing.any(axis=0)):
        for start, stop in _gap_runs(missing[:, k]):
            if stop - start > max_gap or (start == 0 and stop == n_frames):
                continue
            if start == 0:
                out[start:stop, k] = positions[stop, k]
            elif stop == n_frames:
                out[start:stop, k] = positions[start - 1, k]
            else:
                w = (np.arange(start, stop) - (start - 1))[:, None] / (stop - start + 1)
                out[start:stop, k] = (1 - w) * positions[start - 1, k] + w * positions[stop, k]
    return out


def check_missing(tracks: JointTracks, names: Iterable[str],
                  max_missing: float = DEFAULT_MAX_MISSING) -> None:
    """Raise when a needed marker is missing too often, or has a gap too long to fill.

    Args:
        tracks: from :func:`read_c3d` (uses ``meta["missing"]``, the ``(T, K)`` mask of samples
            missing in the file, before gap filling).
        names: the markers that matter, e.g. a rig's ``required_names``; names not in the file
            are left to :func:`~motionprior.io.rig.apply_rig` to report.
        max_missing: largest allowed fraction of frames with the marker missing.

    Raises:
        MotionFormatError: naming the marker, how many frames it misses and its longest gap.
    """
    index = {n: k for k, n in enumerate(tracks.names)}
    mask = tracks.meta.get("missing")
    if mask is None:
        mask = np.isnan(tracks.positions).any(axis=-1)
    n_frames = tracks.positions.shape[0]
    for name in sorted(set(names)):
        k = index.get(name)
        if k is None:
            continue
        n_missing = int(mask[:, k].sum())
        unfilled = bool(np.isnan(tracks.positions[:, k]).any())
        if n_missing > max_missing * n_frames or unfilled:
            runs = _gap_runs(mask[:, k])
            start, stop = max(runs, key=lambda r: r[1] - r[0])
            raise MotionFormatError(
                tracks.path,
                f"marker {name!r} is missing in {n_missing} of {n_frames} frames "
                f"({100.0 * n_missing / n_frames:.0f}%; at most {100.0 * max_missing:.0f}% allowed), "
                f"longest gap {stop - start} frames ({start}-{stop - 1})"
                + ("; gaps that long are not interpolated" if unfilled else ""),
                frame=int(start),
            )


def read_c3d(path: str | os.PathLike, *, max_gap_s: float = DEFAULT_MAX_GAP_S,
             required: Iterable[str] | None = None,
             max_missing: float = DEFAULT_MAX_MISSING) -> JointTracks:
    """Read the 3D marker trajectories of a C3D file.

    Args:
        path: the ``.c3d`` file.
        max_gap_s: longest run of missing samples, in seconds, to fill by interpolation.
        required: markers that must be present often enough (see :func:`check_missing`);
            ``None`` checks nothing, leaving long gaps as NaN.
        max_missing: for ``required``, the largest allowed fraction of missing frames.

    Returns:
        :class:`JointTracks`: names ``(K,)`` cleaned marker labels; positions ``(T, K, 3)``
        float64 in the file's units and axes; fps from ``POINT:RATE``; ``meta`` holds
        ``units`` (``POINT:UNITS``), ``labels`` (as written), ``missing`` ``(T, K)`` bool
        (missing in the file) and ``first_frame``.

    Raises:
        MotionPriorError: if ezc3d is not installed or the file does not exist.
        MotionFormatError: if the file cannot be parsed, has no points or no valid rate, or a
            ``required`` marker is missing too often.
    """
    path = Path(path)
    if not path.is_file():
        raise MotionPriorError(f"{path}: no such file")
    ezc3d = _import_ezc3d()
    try:
        c3d = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises bare RuntimeError/IOError for corrupt files
        raise MotionFormatError(path, f"not a readable C3D file: {exc}") from exc
    params = c3d["parameters"]
    points = np.asarray(c3d["data"]["points"], dtype=np.float64)  # (4, K, T), homogeneous
    if points.ndim != 3 or points.shape[1] == 0 or points.shape[2] == 0:
        raise MotionFormatError(path, f"holds no 3D points (data shape {points.shape})")
    positions = np.ascontiguousarray(points[:3].transpose(2, 1, 0))  # (T, K, 3)
    residuals = c3d["data"].get("meta_points", {}).get("residuals")
    missing = np.isnan(positions).any(axis=-1) | (positions == 0.0).all(axis=-1)
    if residuals is not None and np.shape(residuals)[1:] == positions.shape[1::-1]:
        missing |= np.asarray(residuals)[0].T < 0
    positions[missing] = np.nan

    rate = _param(params, "POINT", "RATE")
    fps = float(rate[0]) if rate is not None and len(rate) else float(c3d["header"]["points"]["frame_rate"])
    if not np.isfinite(fps) or fps <= 0:
        raise MotionFormatError(path, f"POINT:RATE must be a positive frame rate; got {fps}")
    units = _param(params, "POINT", "UNITS")
    raw_labels = list(_param(params, "POINT", "LABELS") or [])
    tracks = JointTracks(
        names=_labels(params, positions.shape[1]),
        positions=fill_gaps(positions, max_gap=int(round(max_gap_s * fps))),
        fps=fps,
        path=str(path),
        meta={"units": str(units[0]).strip() if units else "", "labels": raw_labels,
              "missing": missing, "first_frame": int(c3d["header"]["points"]["first_frame"])},
    )
    if required is not None:
        check_missing(tracks, required, max_missing)
    return tracks
