"""Reader for Biovision Hierarchy (``.bvh``) motion files.

:func:`read_bvh` parses the HIERARCHY and MOTION sections and runs forward kinematics over all
frames at once, returning the world position of every joint and End Site as
:class:`~motionprior.io.rig.JointTracks` in the file's own units and axes.

Conventions (those of the BVH format as written by MotionBuilder, cgspeed, DAZ, iClone):

* a joint's local transform is ``translate(OFFSET + position channels)`` followed by the
  rotation channels applied in the order they are listed (intrinsic: ``R = R_1 @ R_2 @ R_3``),
  angles in degrees;
* a joint's world transform is its parent's world transform times its local transform;
* the End Site of joint ``X`` is the point ``OFFSET`` in ``X``'s frame, named ``"X/End"``
  (a second End Site of the same joint, which no exporter writes, would be ``"X/End2"``).

Example (positions are ``(T, K, 3)``, here in CMU units):
    >>> tracks = read_bvh("01_01.bvh")                       # doctest: +SKIP
    >>> tracks.positions.shape                               # doctest: +SKIP
    (2752, 38, 3)
    >>> tracks.names[:3], tracks.fps                         # doctest: +SKIP
    (['Hips', 'LHipJoint', 'LeftUpLeg'], 120.0)
"""

from __future__ import annotations

import io
import math
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MotionFormatError
from .rig import JointTracks

_POSITION_AXES = {"Xposition": 0, "Yposition": 1, "Zposition": 2}
_ROTATION_AXES = {"Xrotation": 0, "Yrotation": 1, "Zrotation": 2}
_KEYWORDS = {"HIERARCHY", "ROOT", "JOINT", "End", "OFFSET", "CHANNELS", "MOTION", "{", "}"}
_FRAMES_RE = re.compile(r"^\s*Frames\s*:\s*(\S*)\s*$")
_FRAME_TIME_RE = re.compile(r"^\s*Frame\s+Time\s*:\s*(\S*)\s*$")


# ----------------------------------------------------------------------------------------------
# Hierarchy


@dataclass
class _Node:
    """One point of the hierarchy: a joint or an End Site."""

    name: str
    parent: int
    offset: np.ndarray | None = None
    channels: tuple[str, ...] = ()
    is_end: bool = False
    end_sites: int = 0


class _Tokens:
    """Whitespace-separated tokens of the file's header lines, each with its 1-based line number.

    Lines are pulled lazily from the raw bytes so that the (large) MOTION block is never
    tokenised here; :attr:`offset` is the byte offset just past the last line read.
    """

    def __init__(self, data: bytes) -> None:
        self._data = data
        self.offset = 0
        self.line = 0
        self._pending: list[str] = []

    def next_line(self) -> str | None:
        """The next raw line (without its end), or ``None`` at the end of the file."""
        if self.offset >= len(self._data):
            return None
        end = self._data.find(b"\n", self.offset)
        end = len(self._data) if end < 0 else end + 1
        raw = self._data[self.offset:end]
        self.offset = end
        self.line += 1
        return raw.decode("utf-8", errors="replace").rstrip("\r\n")

    def peek(self) -> str | None:
        while not self._pending:
            text = self.next_line()
            if text is None:
                return None
            self._pending = text.split()
        return self._pending[0]

    def pop(self) -> str | None:
        if self._pending or self.peek() is not None:
            return self._pending.pop(0)
        return None

    def rest_of_line(self) -> list[str]:
        """The tokens left on the current line (consumed)."""
        rest, self._pending = self._pending, []
        return rest

    def at_line_end(self) -> bool:
        return not self._pending


def _parse_hierarchy(tok: _Tokens, path: str) -> list[_Node]:
    """Parse ``HIERARCHY`` up to and including the ``MOTION`` keyword.

    Returns the nodes in file order (every parent before its children).
    """
    first = tok.pop()
    if first != "HIERARCHY":
        raise MotionFormatError(
            path, f"a BVH file starts with 'HIERARCHY'; found {_show(first)}", line=tok.line
        )
    nodes: list[_Node] = []
    names: set[str] = set()
    while True:
        word = tok.pop()
        if word == "ROOT":
            _parse_joint(tok, path, nodes, names, parent=-1)
        elif word == "MOTION":
            if not nodes:
                raise MotionFormatError(path, "HIERARCHY defines no ROOT joint", line=tok.line)
            if not tok.at_line_end():
                raise MotionFormatError(
                    path, f"unexpected {_show(tok.peek())} after 'MOTION'", line=tok.line
                )
            return nodes
        elif word is None:
            what = "the MOTION section is missing" if nodes else "the HIERARCHY has no ROOT"
            raise MotionFormatError(path, f"file ends after the hierarchy: {what}", line=tok.line)
        elif word == "}":
            raise MotionFormatError(path, "unbalanced braces: '}' without a matching '{'",
                                    line=tok.line)
        else:
            raise MotionFormatError(
                path, f"expected 'ROOT' or 'MOTION' after the hierarchy; found {_show(word)}",
                line=tok.line,
            )


def _parse_joint(tok: _Tokens, path: str, nodes: list[_Node], names: set[str], parent: int
                 ) -> None:
    """Parse one ``ROOT``/``JOINT`` block (its keyword already consumed) and its children."""
    line = tok.line
    name_tokens = tok.rest_of_line()
    opens_here = bool(name_tokens) and name_tokens[-1] == "{"
    if opens_here:
        name_tokens = name_tokens[:-1]
    if not name_tokens:
        raise MotionFormatError(path, "joint without a name", line=line)
    name = " ".join(name_tokens)
    if name in names:
        raise MotionFormatError(path, f"joint name {name!r} is used twice", line=line)
    index = len(nodes)
    names.add(name)
    nodes.append(_Node(name=name, parent=parent))
    if not opens_here:
        _expect_open(tok, path, f"joint {name!r}")
    node = nodes[index]
    while True:
        word = tok.pop()
        if word == "OFFSET":
            node.offset = _read_offset(tok, path, node.name)
        elif word == "CHANNELS":
            node.channels = _read_channels(tok, path, node.name)
        elif word == "JOINT":
            _parse_joint(tok, path, nodes, names, parent=index)
        elif word == "End":
            _parse_end_site(tok, path, nodes, parent=index)
        elif word == "}":
            break
        elif word is None:
            raise MotionFormatError(
                path,
                f"file is truncated inside the HIERARCHY: joint {name!r} (line {line}) is never "
                "closed with '}'",
                line=tok.line,
            )
        elif word == "MOTION":
            raise MotionFormatError(
                path,
                f"unbalanced braces: 'MOTION' reached while joint {name!r} (line {line}) is "
                "still open",
                line=tok.line,
            )
        else:
            raise MotionFormatError(
                path, f"unexpected {_show(word)} in joint {name!r}", line=tok.line
            )
    if node.offset is None:
        raise MotionFormatError(path, f"joint {name!r} has no OFFSET", line=line)


def _parse_end_site(tok: _Tokens, path: str, nodes: list[_Node], parent: int) -> None:
    line = tok.line
    if tok.pop() != "Site":
        raise MotionFormatError(path, "expected 'End Site'", line=line)
    owner = nodes[parent]
    owner.end_sites += 1
    suffix = "End" if owner.end_sites == 1 else f"End{owner.end_sites}"
    rest = tok.rest_of_line()
    if rest not in ([], ["{"]):
        raise MotionFormatError(path, f"unexpected {_show(rest[0])} after 'End Site'", line=line)
    if not rest:
        _expect_open(tok, path, f"the End Site of {owner.name!r}")
    node = _Node(name=f"{owner.name}/{suffix}", parent=parent, is_end=True)
    word = tok.pop()
    if word == "OFFSET":
        node.offset = _read_offset(tok, path, node.name)
        word = tok.pop()
    if node.offset is None:
        raise MotionFormatError(path, f"End Site of {owner.name!r} has no OFFSET", line=tok.line)
    if word is None:
        raise MotionFormatError(
            path, f"file is truncated inside the End Site of {owner.name!r} (line {line})",
            line=tok.line,
        )
    if word != "}":
        raise MotionFormatError(
            path, f"expected '}}' to close the End Site of {owner.name!r}; found {_show(word)}",
            line=tok.line,
        )
    nodes.append(node)


def _expect_open(tok: _Tokens, path: str, what: str) -> None:
    word = tok.pop()
    if word != "{":
        raise MotionFormatError(path, f"expected '{{' to open {what}; found {_show(word)}",
                                line=tok.line)


def _read_offset(tok: _Tokens, path: str, name: str) -> np.ndarray:
    line = tok.line
    values = []
    for _ in range(3):
        word = tok.pop()
        if word is None or word in _KEYWORDS or tok.line != line:
            raise MotionFormatError(path, f"OFFSET of {name!r} needs 3 numbers", line=line)
        values.append(_to_float(word, path, line, f"OFFSET of {name!r}"))
    return np.array(values, np.float64)


def _read_channels(tok: _Tokens, path: str, name: str) -> tuple[str, ...]:
    line = tok.line
    count_text = tok.pop()
    if count_text is None or tok.line != line or not count_text.isdigit():
        raise MotionFormatError(
            path, f"CHANNELS of {name!r} must start with a channel count; found "
                  f"{_show(count_text)}", line=line,
        )
    channels = tok.rest_of_line()
    if len(channels) != int(count_text):
        raise MotionFormatError(
            path, f"CHANNELS of {name!r} says {count_text} but lists {len(channels)} channel(s)",
            line=line,
        )
    for ch in channels:
        if ch not in _POSITION_AXES and ch not in _ROTATION_AXES:
            raise MotionFormatError(
                path,
                f"unknown channel name {ch!r} in joint {name!r}; expected X/Y/Z + "
                "'position' or 'rotation'",
                line=line,
            )
    if len(set(channels)) != len(channels):
        raise MotionFormatError(path, f"CHANNELS of {name!r} repeats a channel", line=line)
    return tuple(channels)


# ----------------------------------------------------------------------------------------------
# MOTION header and frames


def _parse_motion_header(tok: _Tokens, path: str) -> tuple[int, str]:
    """Read the ``Frames:`` and ``Frame Time:`` lines; return the frame count and the frame-time
    text. Leaves ``tok.offset`` at the first frame line."""
    frames_line = _next_nonblank(tok)
    m = _FRAMES_RE.match(frames_line or "")
    if m is None:
        raise MotionFormatError(
            path, f"expected 'Frames: N' after MOTION; found {_show_line(frames_line)}",
            line=tok.line,
        )
    if not m.group(1).isdigit():
        raise MotionFormatError(
            path, f"'Frames:' must be a whole number; found {_show(m.group(1))}", line=tok.line
        )
    num_frames = int(m.group(1))
    time_line = _next_nonblank(tok)
    m = _FRAME_TIME_RE.match(time_line or "")
    if m is None:
        raise MotionFormatError(
            path, f"expected 'Frame Time: SECONDS' after 'Frames:'; found "
                  f"{_show_line(time_line)}", line=tok.line,
        )
    frame_time = _to_float(m.group(1), path, tok.line, "'Frame Time:'")
    if not frame_time > 0 or not math.isfinite(frame_time):
        raise MotionFormatError(path, f"'Frame Time:' must be positive; got {m.group(1)}",
                                line=tok.line)
    return num_frames, m.group(1)


def _next_nonblank(tok: _Tokens) -> str | None:
    while True:
        text = tok.next_line()
        if text is None or text.strip():
            return text


def fps_from_frame_time(text: str) -> float:
    """Frames per second from a ``Frame Time:`` value as written in the file.

    Exporters print the frame time rounded (``.0083333``, ``0.016667``), so ``1 / t`` is
    slightly off a whole rate (120.0005 fps), which would defeat exact decimation to 30 fps.
    When a whole rate is within 0.01 % of ``1 / t`` and consistent with the printed digits,
    that rate is returned; otherwise ``1 / t``.

    Example:
        >>> fps_from_frame_time(".0083333"), fps_from_frame_time("0.016667")
        (120.0, 60.0)
    """
    value = float(text)
    fps = 1.0 / value
    mantissa = text.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(text.lower().split("e")[1]) if "e" in text.lower() else 0
    half_ulp = 0.5 * 10.0 ** (exponent - decimals)
    whole = round(fps)
    if (whole > 0 and abs(1.0 / whole - value) <= half_ulp * (1 + 1e-9)
            and abs(fps - whole) <= 1e-4 * fps):
        return float(whole)
    return fps


def _read_frames(data: bytes, start: int, first_line: int, num_frames: int, num_channels: int,
                 path: str) -> np.ndarray:
    """The ``(T, C)`` float64 channel values of the MOTION block starting at byte ``start``."""
    if num_channels == 0:
        return np.zeros((num_frames, 0), np.float64)
    body = data[start:]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy warns (not raises) on an empty input
            values = np.loadtxt(io.BytesIO(body), dtype=np.float64, comments=None, ndmin=2)
    except (ValueError, UserWarning):
        values = None
    if (values is not None and values.shape == (num_frames, num_channels)
            and np.isfinite(values).all()):
        return values
    # The fast path failed or disagrees with the header: re-read line by line, which names the
    # first fault.
    return _read_frames_slowly(body, first_line, num_frames, num_channels, path)


def _read_frames_slowly(body: bytes, first_line: int, num_frames: int, num_channels: int,
                        path: str) -> np.ndarray:
    """Like the fast path of :func:`_read_frames`, but raises a :class:`MotionFormatError` that
    names the first malformed frame line."""
    lines = body.split(b"\n")
    ends_cleanly = body.endswith(b"\n") or body.endswith(b"\r")
    frame = 0
    last_line = first_line
    rows = []
    for i, raw in enumerate(lines):
        words = raw.split()
        if not words:
            continue
        line = first_line + i
        last_line = line
        if frame >= num_frames:
            raise MotionFormatError(
                path, f"more frame lines than 'Frames: {num_frames}' says", line=line, frame=frame
            )
        if len(words) != num_channels:
            is_last = not any(rest.split() for rest in lines[i + 1:])
            if is_last and not ends_cleanly and len(words) < num_channels:
                raise MotionFormatError(
                    path,
                    f"file is truncated: its last frame line has {len(words)} of "
                    f"{num_channels} values; expected {num_frames} frames, found {frame} "
                    "complete ones",
                    line=line, frame=frame,
                )
            raise MotionFormatError(
                path, f"wrong number of values on a frame line: expected {num_channels} "
                      f"(one per channel), got {len(words)}", line=line, frame=frame,
            )
        row = []
        for word in words:
            try:
                value = float(word)
            except ValueError:
                raise MotionFormatError(
                    path, f"non-numeric value {word.decode('utf-8', 'replace')!r}",
                    line=line, frame=frame,
                ) from None
            if not math.isfinite(value):
                raise MotionFormatError(
                    path, f"non-finite value {word.decode('utf-8', 'replace')!r}",
                    line=line, frame=frame,
                )
            row.append(value)
        rows.append(row)
        frame += 1
    if frame < num_frames:
        raise MotionFormatError(
            path, f"file is truncated: 'Frames:' says {num_frames} frames, found {frame}",
            line=last_line, frame=frame,
        )
    return np.array(rows, np.float64).reshape(num_frames, num_channels)


# ----------------------------------------------------------------------------------------------
# Forward kinematics


# Rotation matrices are kept "planar", shaped (3, 3, T): each entry is a contiguous row over the
# frames, so composing rotations is a handful of vector operations per joint instead of T small
# matrix products.

#: For a rotation about axis a, the plane (i, j) it acts in, ordered so +angle turns i towards j.
_PLANE = {0: (1, 2), 1: (2, 0), 2: (0, 1)}


def _rotate_columns(m: np.ndarray, axis: int, cos: np.ndarray, sin: np.ndarray) -> None:
    """In place, ``m <- m @ R_axis(angle)`` for planar rotations ``m`` ``(3, 3, T)``.

    Right-multiplying by an axis rotation only mixes the two columns spanning its plane, so it
    costs two ``(3, T)`` linear combinations.
    """
    i, j = _PLANE[axis]
    col_i = m[:, i] * cos + m[:, j] * sin
    m[:, j] = m[:, j] * cos - m[:, i] * sin
    m[:, i] = col_i


def _identity(num_frames: int) -> np.ndarray:
    m = np.zeros((3, 3, num_frames), np.float64)
    for a in range(3):
        m[a, a] = 1.0
    return m


def _forward_kinematics(nodes: list[_Node], values: np.ndarray) -> np.ndarray:
    """World positions ``(T, K, 3)`` of all nodes from the channel values ``(T, C)``.

    Vectorised over frames; the only Python loop is over the ``K`` nodes (and their channels).
    """
    num_frames = values.shape[0]
    channel_rows = np.ascontiguousarray(values.T)  # (C, T)
    radians = np.deg2rad(channel_rows)
    cos, sin = np.cos(radians), np.sin(radians)
    positions = np.empty((len(nodes), 3, num_frames), np.float64)
    world_rot: list[np.ndarray | None] = [None] * len(nodes)  # None stands for the identity
    column = 0
    for k, node in enumerate(nodes):
        # Local translation (3, T): the OFFSET plus any position channels.
        translation = np.repeat(node.offset[:, None], num_frames, axis=1)
        rotations = []
        for c, ch in enumerate(node.channels, start=column):
            if ch in _POSITION_AXES:
                translation[_POSITION_AXES[ch]] += channel_rows[c]
            else:
                rotations.append((_ROTATION_AXES[ch], c))
        column += len(node.channels)

        parent_rot = world_rot[node.parent] if node.parent >= 0 else None
        if node.parent < 0:
            positions[k] = translation
        elif parent_rot is None:
            positions[k] = positions[node.parent] + translation
        else:
            positions[k] = positions[node.parent] + np.einsum(
                "ijt,jt->it", parent_rot, translation)

        if rotations:
            rot = _identity(num_frames) if parent_rot is None else parent_rot.copy()
            # Intrinsic order: the first listed channel is the leftmost factor of the product.
            for axis, c in rotations:
                _rotate_columns(rot, axis, cos[c], sin[c])
            world_rot[k] = rot
        else:
            world_rot[k] = parent_rot
    return np.ascontiguousarray(positions.transpose(2, 0, 1))


# ----------------------------------------------------------------------------------------------
# Public entry point


def read_bvh(path: str | os.PathLike) -> JointTracks:
    """Read a BVH file and compute the world positions of its joints and End Sites.

    Args:
        path: the ``.bvh`` file.

    Returns:
        :class:`~motionprior.io.rig.JointTracks` with

        * ``names``: ``(K,)`` joint names in file order, End Sites as ``"Joint/End"``;
        * ``positions``: ``(T, K, 3)`` float64 world positions in the file's units and axes;
        * ``fps``: frames per second, ``1 / Frame Time`` (snapped to a whole rate when the
          printed frame time is a rounding of one, see :func:`fps_from_frame_time`);
        * ``meta``: ``parents`` ``(K,)`` int (``-1`` for a root), ``offsets`` ``(K, 3)`` in file
          units, ``channels`` (per point, a tuple of channel names), ``is_end_site`` ``(K,)``
          bool, ``frame_time`` (the stated seconds per frame, float), ``channel_values``
          ``(T, C)`` float64 (the raw MOTION block, degrees and file units).

    Raises:
        MotionFormatError: the file is malformed or truncated; the message names the file, the
            line (counted from 1) or the frame (counted from 0, an index into ``positions``),
            and the fault.
        FileNotFoundError: the file does not exist.
    """
    path_str = str(path)
    data = Path(path).read_bytes()
    tok = _Tokens(data)
    nodes = _parse_hierarchy(tok, path_str)
    num_frames, frame_time_text = _parse_motion_header(tok, path_str)
    num_channels = sum(len(n.channels) for n in nodes)
    values = _read_frames(data, tok.offset, tok.line + 1, num_frames, num_channels, path_str)
    positions = _forward_kinematics(nodes, values)
    meta = {
        "parents": np.array([n.parent for n in nodes], np.int64),
        "offsets": np.stack([n.offset for n in nodes]),
        "channels": [n.channels for n in nodes],
        "is_end_site": np.array([n.is_end for n in nodes], bool),
        "frame_time": float(frame_time_text),
        "channel_values": values,
    }
    return JointTracks(
        names=[n.name for n in nodes],
        positions=positions,
        fps=fps_from_frame_time(frame_time_text),
        path=path_str,
        meta=meta,
    )


def _show(token: str | None) -> str:
    return "the end of the file" if token is None else repr(token)


def _show_line(text: str | None) -> str:
    return "the end of the file" if text is None else repr(text.strip()[:60])


def _to_float(word: str, path: str, line: int, what: str) -> float:
    try:
        value = float(word)
    except ValueError:
        raise MotionFormatError(path, f"non-numeric value {word!r} in {what}", line=line) from None
    if not math.isfinite(value):
        raise MotionFormatError(path, f"non-finite value {word!r} in {what}", line=line)
    return value
