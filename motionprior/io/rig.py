"""Rig joint maps: how a file's joints or markers give the 20 body points.

A rig map is a small YAML file::

    name: my_rig
    scale: 0.01          # multiply file units by this to get metres (or: units: cm | mm | m | inch)
    joints:              # body point -> the rig's joint name; "Name/End" means that joint's End Site
      pelvis: Hips
      l_toe: LeftFoot/End
      # ... all 20 body points

Optional keys: ``up: y | z`` (the file's up axis, default ``y``), ``fps`` (overrides the file's
frame rate), ``detect`` (extra joint names whose presence identifies the rig). A body point may
also map to a list of names, whose positions are averaged (useful for C3D markers).

Every reader (BVH, ASF/AMC, C3D) produces :class:`JointTracks`, positions of named points in the
file's own units; :func:`apply_rig` turns those into the 20 body points in metres, Y up.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from ..errors import RigError
from ..skeleton import JOINT_NAMES

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254, "in": 0.0254}


@dataclass(frozen=True)
class RigMap:
    """A parsed rig joint map. See the module docstring for the YAML format."""

    name: str
    scale: float
    joints: dict[str, tuple[str, ...]]
    up: str = "y"
    fps: float | None = None
    detect: tuple[str, ...] = ()
    source: str = ""

    @property
    def required_names(self) -> set[str]:
        return {n for names in self.joints.values() for n in names}


@dataclass
class JointTracks:
    """Positions of a file's named points, before mapping to the 20 body points.

    Attributes:
        names: ``(K,)`` point names; a BVH End Site of joint ``X`` is named ``"X/End"``.
        positions: ``(T, K, 3)`` float positions in the file's units and axes.
        fps: the frame rate the file states.
        path: the file it came from.
    """

    names: list[str]
    positions: np.ndarray
    fps: float
    path: str
    meta: dict = field(default_factory=dict)


def parse_rig(data: dict, source: str = "<dict>") -> RigMap:
    """Validate a rig mapping (the YAML's content) and return a :class:`RigMap`."""
    if not isinstance(data, dict):
        raise RigError(f"{source}: a rig map must be a YAML mapping; got {type(data).__name__}")
    name = data.get("name")
    if not isinstance(name, str) or not name:
        raise RigError(f"{source}: 'name' must be a non-empty string")
    if "scale" in data and "units" in data:
        raise RigError(f"{source}: give either 'scale' or 'units', not both")
    if "scale" in data:
        scale = data["scale"]
        if not isinstance(scale, (int, float)) or scale <= 0:
            raise RigError(f"{source}: 'scale' must be a positive number; got {scale!r}")
    elif "units" in data:
        if data["units"] not in UNITS:
            raise RigError(f"{source}: 'units' must be one of {sorted(UNITS)}; got {data['units']!r}")
        scale = UNITS[data["units"]]
    else:
        raise RigError(f"{source}: a rig map needs 'scale' (file units to metres) or 'units'")
    joints = data.get("joints")
    if not isinstance(joints, dict):
        raise RigError(f"{source}: 'joints' must map body points to the rig's joint names")
    unknown = sorted(set(joints) - set(JOINT_NAMES))
    if unknown:
        raise RigError(
            f"{source}: unknown body point(s) {unknown}; the body points are {list(JOINT_NAMES)}"
        )
    missing = [j for j in JOINT_NAMES if j not in joints]
    if missing:
        raise RigError(f"{source}: 'joints' must map all 20 body points; missing {missing}")
    parsed: dict[str, tuple[str, ...]] = {}
    for point in JOINT_NAMES:
        value = joints[point]
        names = (value,) if isinstance(value, str) else tuple(value) if isinstance(value, list) else ()
        if not names or not all(isinstance(n, str) and n for n in names):
            raise RigError(f"{source}: joints.{point} must be a joint name or a list of names; got {value!r}")
        parsed[point] = names
    up = data.get("up", "y")
    if up not in ("y", "z"):
        raise RigError(f"{source}: 'up' must be 'y' or 'z'; got {up!r}")
    fps = data.get("fps")
    if fps is not None and (not isinstance(fps, (int, float)) or fps <= 0):
        raise RigError(f"{source}: 'fps' must be a positive number; got {fps!r}")
    detect = tuple(data.get("detect", ()))
    return RigMap(name=name, scale=float(scale), joints=parsed, up=up,
                  fps=None if fps is None else float(fps), detect=detect, source=source)


def load_rig(rig: str | os.PathLike | RigMap) -> RigMap:
    """A built-in rig by name (see :func:`builtin_rigs`) or a rig YAML file by path."""
    if isinstance(rig, RigMap):
        return rig
    text_rig = str(rig)
    builtin = builtin_rigs()
    if text_rig in builtin:
        return builtin[text_rig]
    path = Path(text_rig)
    if not path.is_file():
        raise RigError(
            f"rig {text_rig!r} is neither a built-in rig ({sorted(builtin)}) nor a YAML file"
        )
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise RigError(f"{path}: not valid YAML: {exc}") from exc
    return parse_rig(data, source=str(path))


def builtin_rigs() -> dict[str, RigMap]:
    """The rig maps shipped in ``motionprior/io/rigs/``, by name."""
    out = {}
    for entry in sorted(resources.files("motionprior.io").joinpath("rigs").iterdir(), key=str):
        if entry.name.endswith(".yaml"):
            rig = parse_rig(yaml.safe_load(entry.read_text()), source=f"built-in rig {entry.name}")
            out[rig.name] = rig
    return out


def detect_rig(names: list[str], path: str, candidates: list[RigMap] | None = None) -> RigMap:
    """The built-in rig whose joint names all occur in ``names``; the most specific one wins."""
    present = set(names)
    rigs = candidates if candidates is not None else list(builtin_rigs().values())
    matches = [r for r in rigs if r.required_names <= present and set(r.detect) <= present]
    if not matches:
        raise RigError(
            f"{path}: no built-in rig matches its joint names (first ones: {names[:8]}); "
            "pass rig=NAME or rig=PATH.yaml with a joint map"
        )
    return max(matches, key=lambda r: (len(r.detect), len(r.required_names)))


def apply_rig(tracks: JointTracks, rig: RigMap) -> np.ndarray:
    """Map :class:`JointTracks` to ``(T, 20, 3)`` body points in metres with Y up."""
    index = {n: i for i, n in enumerate(tracks.names)}
    missing = sorted(n for n in rig.required_names if n not in index)
    if missing:
        raise RigError(
            f"{tracks.path}: rig '{rig.name}' maps body points to joint(s) {missing} that the file "
            f"does not have (it has {len(tracks.names)}, e.g. {tracks.names[:8]})"
        )
    out = np.empty((tracks.positions.shape[0], len(JOINT_NAMES), 3), np.float64)
    for j, point in enumerate(JOINT_NAMES):
        cols = [index[n] for n in rig.joints[point]]
        out[:, j] = tracks.positions[:, cols].mean(axis=1)
    out *= rig.scale
    if rig.up == "z":
        # (x, y, z) z-up right-handed -> (x, z, -y) y-up right-handed
        out = np.stack([out[..., 0], out[..., 2], -out[..., 1]], axis=-1)
    return out.astype(np.float32)
