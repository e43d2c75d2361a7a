"""Acclaim ASF skeletons and AMC motions (the CMU and HDM05 mocap formats).

An ASF file defines a skeleton of bones in a rest pose: each bone has a ``direction`` (a unit
vector in world coordinates at rest), a ``length``, a local frame given by ``axis`` (Euler
angles and their order) and its rotational degrees of freedom ``dof``. An AMC file gives, frame
by frame, the values of those degrees of freedom. Forward kinematics follows the usual CMU
convention: with ``C`` the bone's axis rotation and ``M`` the rotation built from its AMC values,

    local = C · M · C⁻¹,    world = world_parent · local,
    end   = start + world · direction · length,    start = end of the parent bone.

:func:`read_asf_amc` returns :class:`~motionprior.io.rig.JointTracks` with the point ``"root"``,
and for every bone ``b`` the point ``"b"`` (where ``b`` starts, i.e. its parent's end) and
``"b/End"`` (where it ends). Positions stay in the file's length units; for CMU files
(``:units length 0.45``) one unit is ``1/0.45`` inch, i.e. ``0.0254 / 0.45 ≈ 0.056444`` m.

Example:
    >>> from motionprior.io.asf_amc import read_asf_amc
    >>> tracks = read_asf_amc("mocap/cmu/original/fairmotion/01_01.amc")  # doctest: +SKIP
    >>> tracks.positions.shape, tracks.fps  # finds 01.asf beside it      # doctest: +SKIP
    ((2751, 61, 3), 120.0)
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MotionFormatError, MotionPriorError
from .rig import JointTracks

#: Frame rate of CMU and HDM05 AMC files, which do not state one.
AMC_DEFAULT_FPS = 120.0

_AXES = "xyz"
_ROTATION_DOFS = ("rx", "ry", "rz")
_ROOT_CHANNELS = ("tx", "ty", "tz", "rx", "ry", "rz")


# --------------------------------------------------------------------------------------------
# data


@dataclass(frozen=True)
class AsfBone:
    """One ASF bone.

    Attributes:
        name: the bone's name.
        direction: ``(3,)`` unit vector, the bone's direction in the rest pose (world axes).
        length: length in the file's units.
        axis: ``(3,)`` Euler angles of the bone's local frame, in radians.
        axis_order: the axes of ``axis`` in the order they are applied, e.g. ``"xyz"``.
        dof: the degrees of freedom, in the order the AMC gives them (``rx``, ``ry``, ``rz``,
            ``l``).
        limits: ``(len(dof), 2)`` range of each degree of freedom as written (not enforced).
    """

    name: str
    direction: np.ndarray
    length: float
    axis: np.ndarray
    axis_order: str
    dof: tuple[str, ...] = ()
    limits: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))


@dataclass(frozen=True)
class AsfSkeleton:
    """A parsed ASF file.

    Attributes:
        path: the file.
        bones: the bones by name, in file order.
        children: child bone names of every bone and of ``"root"``, in hierarchy order.
        root_order: the channels of the root's AMC line, e.g. ``("tx", "ty", "tz", "rx", ...)``.
        root_axis: order of the root ``orientation`` angles, e.g. ``"xyz"``.
        root_position: ``(3,)`` static root offset, file units.
        root_orientation: ``(3,)`` root frame angles, radians.
        length_unit: the ``:units length`` value (file units per inch for CMU).
        angle_unit: ``"deg"`` or ``"rad"``, the unit of angles in the ASF.
    """

    path: str
    bones: dict[str, AsfBone]
    children: dict[str, tuple[str, ...]]
    root_order: tuple[str, ...] = _ROOT_CHANNELS
    root_axis: str = "xyz"
    root_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    root_orientation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length_unit: float = 1.0
    angle_unit: str = "deg"

    def dof_count(self, bone: str) -> int:
        """Number of values a bone's (or ``"root"``'s) AMC line holds."""
        return len(self.root_order) if bone == "root" else len(self.bones[bone].dof)

    def topological_order(self) -> list[str]:
        """Bone names, every parent before its children (depth first, hierarchy order)."""
        order: list[str] = []
        stack = list(reversed(self.children.get("root", ())))
        while stack:
            name = stack.pop()
            order.append(name)
            stack.extend(reversed(self.children.get(name, ())))
        return order


@dataclass(frozen=True)
class AmcMotion:
    """A parsed AMC file.

    Attributes:
        path: the file.
        frame_numbers: ``(T,)`` the frame numbers the file states.
        values: per bone (and ``"root"``) a ``(T, n)`` float64 array of its AMC values, in the
            order of its ``dof`` (the root's: its ``order``); angles still in the file's unit.
        angle_unit: ``"deg"`` or ``"rad"``.
    """

    path: str
    frame_numbers: np.ndarray
    values: dict[str, np.ndarray]
    angle_unit: str


# --------------------------------------------------------------------------------------------
# rotations


def axis_rotation(axis: str, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices about ``axis`` (``"x"``, ``"y"`` or ``"z"``).

    Args:
        axis: the axis.
        angle: ``(...)`` angles in radians.

    Returns:
        ``(..., 3, 3)`` float64 matrices acting on column vectors.
    """
    angle = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    i = _AXES.index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    out = np.zeros(angle.shape + (3, 3))
    out[..., i, i] = 1.0
    out[..., j, j] = c
    out[..., k, k] = c
    out[..., j, k] = -s
    out[..., k, j] = s
    return out


def euler_matrix(angles: np.ndarray, order: str) -> np.ndarray:
    """Rotation that applies the Euler angles in ``order``, the first axis first.

    Args:
        angles: ``(..., len(order))`` radians.
        order: axes such as ``"xyz"``; ``"xyz"`` gives ``Rz · Ry · Rx``.

    Returns:
        ``(..., 3, 3)`` float64.
    """
    angles = np.asarray(angles, dtype=np.float64)
    out = np.broadcast_to(np.eye(3), angles.shape[:-1] + (3, 3)).copy()
    for n, axis in enumerate(order):
        out = axis_rotation(axis, angles[..., n]) @ out
    return out


# --------------------------------------------------------------------------------------------
# text helpers


def _read_lines(path: Path) -> list[tuple[int, list[str]]]:
    """``(line number, tokens)`` of every non-empty line, comments (``#``) removed."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise MotionPriorError(f"{path}: cannot read: {exc}") from exc
    # latin-1 decodes any byte: HDM05 headers hold non-UTF-8 file names in comments.
    text = raw.decode("latin-1")
    out = []
    for number, line in enumerate(text.splitlines(), start=1):
        if "#" in line:
            line = line.split("#", 1)[0]
        tokens = line.split()
        if tokens:
            out.append((number, tokens))
    return out


def _floats(path: Path, tokens: list[str], line: int, what: str, count: int | None = None,
            frame: int | None = None) -> np.ndarray:
    if count is not None and len(tokens) != count:
        raise MotionFormatError(path, f"{what}: expected {count} number(s), got {len(tokens)}",
                                line=line, frame=frame)
    values = np.empty(len(tokens))
    for n, token in enumerate(tokens):
        try:
            values[n] = float(token)
        except ValueError:
            raise MotionFormatError(
                path, f"{what}: value {n + 1} {token!r} is not a number", line=line, frame=frame
            ) from None
    return values


def _angle_scale(unit: str) -> float:
    return np.pi / 180.0 if unit == "deg" else 1.0


def _axis_order(path: Path, token: str, line: int) -> str:
    order = token.lower()
    if sorted(order) != ["x", "y", "z"]:
        raise MotionFormatError(path, f"axis order {token!r} is not a permutation of XYZ", line=line)
    return order


# --------------------------------------------------------------------------------------------
# ASF


def _sections(path: Path, lines: list[tuple[int, list[str]]]) -> dict[str, tuple[int, list]]:
    """Split ASF lines into ``{keyword: (line, [(line, tokens), ...])}``; a keyword line's
    own trailing tokens become its first entry."""
    sections: dict[str, tuple[int, list]] = {}
    current = None
    for number, tokens in lines:
        if tokens[0].startswith(":"):
            current = tokens[0][1:].lower()
            if current in sections:
                raise MotionFormatError(path, f"section ':{current}' appears twice", line=number)
            body = [(number, tokens[1:])] if len(tokens) > 1 else []
            sections[current] = (number, body)
        elif current is None:
            raise MotionFormatError(path, f"text {tokens[0]!r} before the first ':section'", line=number)
        else:
            sections[current][1].append((number, tokens))
    return sections


def _parse_units(path: Path, body: list) -> tuple[float, str]:
    length, angle = 1.0, "deg"
    for number, tokens in body:
        for key, value in zip(tokens[::2], tokens[1::2]):
            key = key.lower()
            if key == "length":
                length = float(_floats(path, [value], number, "units length")[0])
                if length <= 0:
                    raise MotionFormatError(path, f"units length must be positive; got {value}", line=number)
            elif key == "angle":
                unit = value.lower()
                if unit not in ("deg", "rad"):
                    raise MotionFormatError(path, f"units angle must be deg or rad; got {value!r}", line=number)
                angle = unit
    return length, angle


def _parse_root(path: Path, body: list, angle_scale: float) -> dict:
    root: dict = {}
    for number, tokens in body:
        key, rest = tokens[0].lower(), tokens[1:]
        if key == "order":
            channels = tuple(t.lower() for t in rest)
            bad = [c for c in channels if c not in _ROOT_CHANNELS]
            if bad or len(set(channels)) != len(channels):
                raise MotionFormatError(path, f"root order {rest} must list distinct channels of "
                                        "TX TY TZ RX RY RZ", line=number)
            root["root_order"] = channels
        elif key == "axis":
            if len(rest) != 1:
                raise MotionFormatError(path, "root axis must be one order such as XYZ", line=number)
            root["root_axis"] = _axis_order(path, rest[0], number)
        elif key == "position":
            root["root_position"] = _floats(path, rest, number, "root position", 3)
        elif key == "orientation":
            root["root_orientation"] = _floats(path, rest, number, "root orientation", 3) * angle_scale
    return root


def _parse_limits(path: Path, items: list, number: int) -> np.ndarray:
    text = " ".join(items)
    pairs = re.findall(r"\(([^()]*)\)", text)
    if re.sub(r"\([^()]*\)", "", text).strip():
        raise MotionFormatError(path, f"limits must be pairs like (-10 170); got {text!r}", line=number)
    out = np.empty((len(pairs), 2))
    for n, pair in enumerate(pairs):
        parts = pair.split()
        if len(parts) != 2:
            raise MotionFormatError(path, f"limit {n + 1} ({pair}) must hold two numbers", line=number)
        for m, part in enumerate(parts):
            try:
                out[n, m] = float(part)  # accepts inf / -inf, which some exporters write
            except ValueError:
                raise MotionFormatError(path, f"limit value {part!r} is not a number", line=number) from None
    return out


def _parse_bone(path: Path, block: list, angle_scale: float) -> AsfBone:
    begin_line = block[0][0]
    fields: dict = {}
    limit_items: list[str] = []
    limit_line = begin_line
    in_limits = False
    for number, tokens in block:
        key = tokens[0].lower()
        if in_limits and tokens[0].startswith("("):
            limit_items.extend(tokens)
            continue
        in_limits = False
        rest = tokens[1:]
        if key == "name":
            if len(rest) != 1:
                raise MotionFormatError(path, "bone name must be one word", line=number)
            fields["name"] = rest[0]
        elif key == "direction":
            fields["direction"] = (_floats(path, rest, number, "bone direction", 3), number)
        elif key == "length":
            fields["length"] = float(_floats(path, rest, number, "bone length", 1)[0])
        elif key == "axis":
            if len(rest) != 4:
                raise MotionFormatError(path, "bone axis must be three angles and an order such "
                                        f"as XYZ; got {len(rest)} item(s)", line=number)
            angles = _floats(path, rest[:3], number, "bone axis", 3) * angle_scale
            fields["axis"] = (angles, _axis_order(path, rest[3], number))
        elif key == "dof":
            dof = tuple(t.lower() for t in rest)
            bad = [d for d in dof if d not in _ROTATION_DOFS + ("l",)]
            if bad:
                raise MotionFormatError(
                    path, f"dof {bad} not supported (supported: rx ry rz l)", line=number
                )
            fields["dof"] = dof
        elif key == "limits":
            in_limits, limit_line = True, number
            limit_items.extend(rest)
        # Other keys (id, bodymass, cofmass, ...) do not affect positions.
    name = fields.get("name")
    if name is None:
        raise MotionFormatError(path, "bone block has no 'name'", line=begin_line)
    for key in ("direction", "length"):
        if key not in fields:
            raise MotionFormatError(path, f"bone {name!r} has no '{key}'", line=begin_line)
    direction, dir_line = fields["direction"]
    norm = float(np.linalg.norm(direction))
    if norm == 0.0:
        raise MotionFormatError(path, f"bone {name!r} has a zero direction", line=dir_line)
    dof = fields.get("dof", ())
    limits = _parse_limits(path, limit_items, limit_line) if limit_items else np.zeros((0, 2))
    if limit_items and len(limits) != len(dof):
        raise MotionFormatError(path, f"bone {name!r} has {len(dof)} dof but {len(limits)} limits",
                                line=limit_line)
    axis, axis_order = fields.get("axis", (np.zeros(3), "xyz"))
    return AsfBone(name=name, direction=direction / norm, length=fields["length"], axis=axis,
                   axis_order=axis_order, dof=dof, limits=limits)


def _blocks(path: Path, body: list, section: str) -> list[list]:
    """The ``begin ... end`` blocks of a section."""
    blocks, current = [], None
    for number, tokens in body:
        key = tokens[0].lower()
        if key == "begin":
            if current is not None:
                raise MotionFormatError(path, f":{section}: 'begin' inside an open block", line=number)
            current = [(number, tokens[1:] or ["begin"])]
        elif key == "end":
            if current is None:
                raise MotionFormatError(path, f":{section}: 'end' without 'begin'", line=number)
            blocks.append(current)
            current = None
        elif current is None:
            raise MotionFormatError(path, f":{section}: {tokens[0]!r} outside a begin/end block", line=number)
        else:
            current.append((number, tokens))
    if current is not None:
        raise MotionFormatError(path, f":{section}: block opened at line {current[0][0]} has no "
                                "'end' (truncated file?)", line=current[0][0])
    return blocks


def _parse_hierarchy(path: Path, body: list, bones: dict[str, AsfBone], line: int) -> dict:
    blocks = _blocks(path, body, "hierarchy")
    if len(blocks) != 1:
        raise MotionFormatError(path, f":hierarchy must hold one begin/end block; got {len(blocks)}", line=line)
    children: dict[str, tuple[str, ...]] = {}
    parent_of: dict[str, str] = {}
    for number, tokens in blocks[0][1:]:
        parent, kids = tokens[0], tokens[1:]
        for name in [parent, *kids]:
            if name != "root" and name not in bones:
                raise MotionFormatError(path, f":hierarchy names unknown bone {name!r}", line=number)
        for kid in kids:
            if kid == "root" or kid in parent_of:
                raise MotionFormatError(path, f":hierarchy gives bone {kid!r} a second parent", line=number)
            parent_of[kid] = parent
        children[parent] = children.get(parent, ()) + tuple(kids)
    unreached = [b for b in bones if b not in parent_of]
    if unreached:
        raise MotionFormatError(path, f"bone(s) {unreached} are not in :hierarchy", line=line)
    return children


def read_asf(path: str | os.PathLike) -> AsfSkeleton:
    """Parse an ASF skeleton file.

    Raises:
        MotionFormatError: for missing sections (``:root``, ``:bonedata``, ``:hierarchy``;
            ``:units`` defaults to ``length 1``, ``angle deg``), malformed
            values, unknown bones in the hierarchy, or bones not reachable from the root.
    """
    path = Path(path)
    sections = _sections(path, _read_lines(path))
    for required in ("root", "bonedata"):
        if required not in sections:
            raise MotionFormatError(path, f"missing section ':{required}' (not an ASF file, or truncated?)")
    length_unit, angle_unit = _parse_units(path, sections.get("units", (0, []))[1])
    scale = _angle_scale(angle_unit)
    root = _parse_root(path, sections["root"][1], scale)
    bones: dict[str, AsfBone] = {}
    for block in _blocks(path, sections["bonedata"][1], "bonedata"):
        bone = _parse_bone(path, block, scale)
        if bone.name in bones or bone.name == "root":
            raise MotionFormatError(path, f"bone name {bone.name!r} is used twice", line=block[0][0])
        bones[bone.name] = bone
    if not bones:
        raise MotionFormatError(path, ":bonedata holds no bones", line=sections["bonedata"][0])
    if "hierarchy" not in sections:
        raise MotionFormatError(path, "missing section ':hierarchy' (truncated file?)")
    children = _parse_hierarchy(path, sections["hierarchy"][1], bones, sections["hierarchy"][0])
    return AsfSkeleton(path=str(path), bones=bones, children=children, length_unit=length_unit,
                       angle_unit=angle_unit, **root)


# --------------------------------------------------------------------------------------------
# AMC


def _is_frame_number(tokens: list[str]) -> bool:
    return len(tokens) == 1 and tokens[0].isdigit()


def _bone_label(skeleton: AsfSkeleton, name: str) -> str:
    if name == "root":
        return f"bone 'root' (order {' '.join(skeleton.root_order).upper()})"
    return f"bone {name!r} (dof {' '.join(skeleton.bones[name].dof)})"


def read_amc(path: str | os.PathLike, skeleton: AsfSkeleton) -> AmcMotion:
    """Parse an AMC motion file against its skeleton.

    Raises:
        MotionFormatError: naming the line and frame, for an unknown bone, a wrong number of
            values (expected vs got), a non-numeric value, a bone given twice in a frame, frame
            numbers that do not count up by one, a frame that lacks bones of a
            ``:FULLY-SPECIFIED`` file (e.g. a truncated last frame), or no frames at all.
    """
    path = Path(path)
    lines = _read_lines(path)
    fully_specified = False
    angle_unit = skeleton.angle_unit
    start = 0
    for start, (number, tokens) in enumerate(lines):
        if not tokens[0].startswith(":"):
            break
        keyword = tokens[0].upper()
        if keyword == ":FULLY-SPECIFIED":
            fully_specified = True
        elif keyword == ":DEGREES":
            angle_unit = "deg"
        elif keyword == ":RADIANS":
            angle_unit = "rad"
    else:
        start = len(lines)

    counts = {name: skeleton.dof_count(name) for name in ("root", *skeleton.bones)}
    rows: dict[str, list[list[float]]] = {name: [] for name in counts}
    row_frames: dict[str, list[int]] = {name: [] for name in counts}
    row_lines: dict[str, list[int]] = {name: [] for name in counts}
    frame_numbers: list[int] = []
    frame_lines: list[int] = []
    seen: set[str] = set()

    def close_frame() -> None:
        if not fully_specified or not frame_numbers:
            return
        lacking = [n for n, c in counts.items() if c > 0 and n not in seen]
        if lacking:
            raise MotionFormatError(
                path, f"frame lacks bone(s) {lacking} of a :FULLY-SPECIFIED file (truncated file?)",
                line=frame_lines[-1], frame=frame_numbers[-1],
            )

    for number, tokens in lines[start:]:
        if _is_frame_number(tokens):
            close_frame()
            frame = int(tokens[0])
            if frame_numbers and frame != frame_numbers[-1] + 1:
                raise MotionFormatError(path, f"frame number {frame} follows frame {frame_numbers[-1]}; "
                                        "frames must count up by one", line=number, frame=frame)
            frame_numbers.append(frame)
            frame_lines.append(number)
            seen = set()
            continue
        frame = frame_numbers[-1] if frame_numbers else None
        name, items = tokens[0], tokens[1:]
        if tokens[0].startswith(":"):
            raise MotionFormatError(path, f"keyword {name!r} after the motion data began", line=number, frame=frame)
        if frame is None:
            raise MotionFormatError(path, f"bone line {name!r} before the first frame number", line=number)
        if name not in counts:
            raise MotionFormatError(path, f"unknown bone {name!r} (not in {Path(skeleton.path).name})",
                                    line=number, frame=frame)
        if name in seen:
            raise MotionFormatError(path, f"bone {name!r} appears twice in one frame", line=number, frame=frame)
        seen.add(name)
        values = None
        if len(items) == counts[name]:
            try:
                values = [float(item) for item in items]
            except ValueError:
                pass
        if values is None:  # the slow path says which count or token is wrong
            _floats(path, items, number, _bone_label(skeleton, name), counts[name], frame=frame)
        rows[name].append(values)
        row_frames[name].append(len(frame_numbers) - 1)
        row_lines[name].append(number)
    close_frame()
    if not frame_numbers:
        raise MotionFormatError(path, "no frames (an AMC file lists frame numbers, each followed by "
                                "'bone values...' lines)")

    n_frames = len(frame_numbers)
    values_out: dict[str, np.ndarray] = {}
    for name, count in counts.items():
        # Bones a partially specified file leaves out of a frame keep their rest values (zero).
        arr = np.zeros((n_frames, count))
        if rows[name]:
            given = np.asarray(rows[name]).reshape(-1, count)
            bad = np.flatnonzero(~np.isfinite(given).all(axis=1))
            if bad.size:
                row = int(bad[0])
                raise MotionFormatError(
                    path, f"{_bone_label(skeleton, name)}: values must be finite; got {rows[name][row]}",
                    line=row_lines[name][row], frame=frame_numbers[row_frames[name][row]],
                )
            arr[row_frames[name]] = given
        values_out[name] = arr
    return AmcMotion(path=str(path), frame_numbers=np.asarray(frame_numbers), values=values_out,
                     angle_unit=angle_unit)


# --------------------------------------------------------------------------------------------
# forward kinematics


def _root_transform(skeleton: AsfSkeleton, values: np.ndarray, angle_scale: float):
    """World position ``(T, 3)`` and rotation ``(T, 3, 3)`` of the root."""
    order = skeleton.root_order
    position = np.broadcast_to(skeleton.root_position, (values.shape[0], 3)).copy()
    for n, channel in enumerate(order):
        if channel.startswith("t"):
            position[:, _AXES.index(channel[1])] += values[:, n]
    rot_cols = [n for n, c in enumerate(order) if c.startswith("r")]
    rot_axes = "".join(order[n][1] for n in rot_cols)
    motion = euler_matrix(values[:, rot_cols] * angle_scale, rot_axes)
    frame = euler_matrix(skeleton.root_orientation, skeleton.root_axis)
    return position, frame @ motion @ frame.T


def _bone_local(bone: AsfBone, values: np.ndarray, angle_scale: float):
    """Local rotation ``(T, 3, 3)`` and extra length ``(T,)`` of a bone from its AMC values."""
    rot_cols = [n for n, d in enumerate(bone.dof) if d in _ROTATION_DOFS]
    rot_axes = "".join(bone.dof[n][1] for n in rot_cols)
    c = euler_matrix(bone.axis, bone.axis_order)
    local = c @ euler_matrix(values[:, rot_cols] * angle_scale, rot_axes) @ c.T
    stretch = values[:, bone.dof.index("l")] if "l" in bone.dof else np.zeros(values.shape[0])
    return local, stretch


def forward_kinematics(skeleton: AsfSkeleton, motion: AmcMotion) -> tuple[list[str], np.ndarray]:
    """Positions of the root and of every bone's start and end.

    Returns:
        names: ``(K,)`` with ``K = 1 + 2 · bones``: ``"root"``, then per bone (parents first)
            ``"b"`` (its start) and ``"b/End"`` (its end).
        positions: ``(T, K, 3)`` float64 in the ASF's length units and axes.
    """
    scale = _angle_scale(motion.angle_unit)
    root_pos, root_rot = _root_transform(skeleton, motion.values["root"], scale)
    end_pos = {"root": root_pos}
    world = {"root": root_rot}
    parent_of = {kid: parent for parent, kids in skeleton.children.items() for kid in kids}
    names, columns = ["root"], [root_pos]
    for name in skeleton.topological_order():
        bone, parent = skeleton.bones[name], parent_of[name]
        local, stretch = _bone_local(bone, motion.values[name], scale)
        world[name] = world[parent] @ local
        offset = np.einsum("tij,j->ti", world[name], bone.direction)
        end_pos[name] = end_pos[parent] + offset * (bone.length + stretch)[:, None]
        names += [name, f"{name}/End"]
        columns += [end_pos[parent], end_pos[name]]
    return names, np.stack(columns, axis=1)


# --------------------------------------------------------------------------------------------
# entry point


def find_asf(amc_path: str | os.PathLike) -> Path:
    """The ASF skeleton of an AMC file, looked for in the AMC's folder.

    The candidates are the AMC name's ``_``-separated prefixes, longest first (``01_01.amc`` →
    ``01.asf``; ``HDM_dg_06-03_03_120.amc`` → ``HDM_dg.asf``), then the folder's only ``.asf``.

    Raises:
        MotionPriorError: naming the candidates searched, when none is found.
    """
    amc_path = Path(amc_path)
    folder = amc_path.parent
    try:
        asf_files = {p.name.lower(): p for p in folder.iterdir() if p.suffix.lower() == ".asf"}
    except OSError as exc:
        raise MotionPriorError(f"{amc_path}: cannot list its folder to find the .asf: {exc}") from exc
    parts = amc_path.stem.split("_")
    candidates = ["_".join(parts[:n]) + ".asf" for n in range(len(parts), 0, -1)]
    for candidate in candidates:
        if candidate.lower() in asf_files:
            return asf_files[candidate.lower()]
    if len(asf_files) == 1:
        return next(iter(asf_files.values()))
    found = f"found {sorted(p.name for p in asf_files.values())}" if asf_files else "found no .asf"
    raise MotionPriorError(
        f"{amc_path}: cannot find its ASF skeleton: looked for {candidates} in {folder} and for a "
        f"single .asf there ({found}); pass asf_path="
    )


def read_asf_amc(amc_path: str | os.PathLike, asf_path: str | os.PathLike | None = None,
                 *, fps: float = AMC_DEFAULT_FPS) -> JointTracks:
    """Read an AMC motion with its ASF skeleton as joint positions.

    Args:
        amc_path: the ``.amc`` file.
        asf_path: its ``.asf``; ``None`` finds it beside the AMC (see :func:`find_asf`).
        fps: the frame rate, which AMC files do not state (CMU and HDM05 record at 120).

    Returns:
        :class:`JointTracks` with names ``"root"``, ``"b"`` (start of bone ``b``) and
        ``"b/End"``; positions ``(T, K, 3)`` float64 in the ASF's length units (CMU: 1/0.45
        inch), Y up; ``meta`` holds ``asf_path``, ``length_unit`` and ``frame_numbers``.

    Raises:
        MotionPriorError: when no ASF is found.
        MotionFormatError: for malformed ASF or AMC content (with line and frame).
    """
    amc_path = Path(amc_path)
    if not amc_path.is_file():
        raise MotionPriorError(f"{amc_path}: no such file")
    asf = Path(asf_path) if asf_path is not None else find_asf(amc_path)
    if not asf.is_file():
        raise MotionPriorError(f"{asf}: no such ASF file (skeleton for {amc_path})")
    skeleton = read_asf(asf)
    motion = read_amc(amc_path, skeleton)
    names, positions = forward_kinematics(skeleton, motion)
    return JointTracks(
        names=names, positions=positions, fps=float(fps), path=str(amc_path),
        meta={"asf_path": str(asf), "length_unit": skeleton.length_unit,
              "frame_numbers": motion.frame_numbers},
    )
