"""Training data: the built-in synthetic default or a folder of mocap, split by subject."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from .errors import MotionPriorError
from .motion import DEFAULT_FPS, Motion


@dataclass(frozen=True)
class DataSplit:
    """Motions split into training and validation by whole subjects."""

    train: list[Motion]
    val: list[Motion]
    val_subjects: tuple[str, ...]

    def summary(self) -> str:
        def frames(ms):
            return sum(m.num_frames for m in ms)

        return (f"train: {len(self.train)} motions, {frames(self.train)} frames; "
                f"val: {len(self.val)} motions, {frames(self.val)} frames "
                f"(subjects {', '.join(self.val_subjects) or 'none'})")


def load_synthetic(num_subjects: int = 10, motions_per_subject: int = 6, num_frames: int = 150,
                   fps: float = DEFAULT_FPS, kinds: Sequence[str] | None = None, seed: int = 0) -> list[Motion]:
    """Generated motions of the built-in default (see :mod:`motionprior.synth`)."""
    from .synth import generate_dataset

    return generate_dataset(num_subjects, motions_per_subject, num_frames=num_frames, fps=fps,
                            kinds=list(kinds) if kinds else None, seed=seed)


def load_folder(root: str | os.PathLike, include: Sequence[str] = (), exclude: Sequence[str] = (),
                rig: str | None = None, fps: float = DEFAULT_FPS, on_error: str = "warn",
                progress: bool = True) -> list[Motion]:
    """Every motion file under ``root`` (or under its ``include`` subfolders), recursively.

    ``exclude`` drops files whose path relative to ``root`` contains any of the given parts.
    """
    from .io import load_motion

    root = Path(root)
    if not root.is_dir():
        raise MotionPriorError(f"data folder {root} does not exist (check MOTIONPRIOR_DATA or data.root)")
    folders = [root / s for s in include] if include else [root]
    motions: list[Motion] = []
    for folder in folders:
        if not folder.is_dir():
            raise MotionPriorError(f"data folder {folder} does not exist")
        loaded = load_motion(folder, rig=rig, fps=fps, on_error=on_error, progress=progress)
        motions.extend(loaded)
    if exclude:
        motions = [m for m in motions
                   if not any(part in Path(m.source).relative_to(root).as_posix() for part in exclude)]
    if not motions:
        raise MotionPriorError(f"no motions loaded from {root} (include={list(include)}, exclude={list(exclude)})")
    return motions


def split_by_subject(motions: Sequence[Motion], val_subjects: Sequence[str] = (),
                     val_fraction: float = 0.0) -> DataSplit:
    """Hold out whole subjects: those named, else every ``1/val_fraction``-th subject."""
    subjects = sorted({m.subject for m in motions})
    chosen = [str(s) for s in val_subjects]
    unknown = [s for s in chosen if s not in subjects]
    if unknown:
        raise MotionPriorError(f"validation subject(s) {unknown} not in the data; subjects are {subjects}")
    if not chosen and val_fraction > 0:
        n_val = max(1, round(val_fraction * len(subjects)))
        step = len(subjects) / n_val
        chosen = [subjects[int(i * step)] for i in range(n_val)]
    held = set(chosen)
    train = [m for m in motions if m.subject not in held]
    val = [m for m in motions if m.subject in held]
    if not train:
        raise MotionPriorError("no training motions left after holding out the validation subjects")
    return DataSplit(train, val, tuple(chosen))


def build_dataset(kind: str, **options) -> list[Motion]:
    """Motions from a data config: ``kind`` is ``synthetic`` or ``folder``."""
    if kind == "synthetic":
        return load_synthetic(**options)
    if kind == "folder":
        return load_folder(**options)
    raise MotionPriorError(f"unknown data kind {kind!r}; expected 'synthetic' or 'folder'")


#: Files of the shared CMU folder that are not takes: a 3-frame reference skeleton, and a BVH
#: copy of the ASF/AMC take 01_01 (as in ``configs/data/cmu.yaml``).
CMU_EXCLUDE: tuple[str, ...] = ("daz/standard.bvh", "original/fairmotion/01_01.bvh")
#: Whole subjects held out of CMU training (subject 7's walks, subject 131).
CMU_VAL_SUBJECTS: tuple[str, ...] = ("7", "131")


def load_cmu(data_root: str | os.PathLike, fps: float = DEFAULT_FPS) -> list[Motion]:
    """The CMU motion capture under ``data_root/mocap/cmu`` (all three BVH rigs and ASF/AMC),
    as ``configs/data/cmu.yaml`` reads it."""
    root = Path(data_root) / "mocap" / "cmu"
    if not root.is_dir():
        raise MotionPriorError(f"no CMU motion capture at {root}; set MOTIONPRIOR_DATA to the shared data folder")
    return load_folder(root, exclude=list(CMU_EXCLUDE), fps=fps, progress=False)
