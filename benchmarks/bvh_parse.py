"""Time motionprior's BVH reader against the ``bvhio`` library, and check that they agree.

Usage::

    MOTIONPRIOR_DATA=../shared python benchmarks/bvh_parse.py [--repeat 3]

For a few real files (DAZ, CC_Base, the original CMU rig in both of its namings) it prints:
file, frames, joints, our seconds (parse + forward kinematics of every joint in every frame),
bvhio seconds (``readAsHierarchy`` plus ``loadPose``/``PositionWorld`` per frame), and the
largest distance between the two libraries' joint positions, in the file's units.

bvhio lets a joint's position channels *replace* its OFFSET, where the BVH convention (and
motionprior) adds them to it. The two agree for roots with a zero OFFSET; for the CC_Base
files, whose root CC_Base_Hip has OFFSET (0, 105.2, 0) cm, bvhio puts the whole body 105 cm
lower. The last column therefore compares again after removing that OFFSET from ours.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from motionprior.io.bvh import read_bvh  # noqa: E402

FILES = (
    "daz/salsa/01.bvh",
    "iclone/subjects/001/001_01.bvh",
    "iclone/subjects/002/002_01.bvh",
    "original/fairmotion/01_01.bvh",
    "original/bvh11/131_01.bvh",
)


def time_ours(path: Path, repeat: int) -> tuple[float, object]:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        tracks = read_bvh(path)
        best = min(best, time.perf_counter() - start)
    return best, tracks


def run_bvhio(path: Path) -> tuple[float, list[str], np.ndarray]:
    """bvhio's world positions ``(T, J, 3)`` of every joint (bvhio has no End Site points)."""
    import bvhio

    start = time.perf_counter()
    root = bvhio.readAsHierarchy(str(path))
    joints = [j for j, _, _ in root.layout()]
    num_frames = root.getKeyframeRange()[1] + 1
    out = np.empty((num_frames, len(joints), 3))
    for frame in range(num_frames):
        root.loadPose(frame)
        for k, joint in enumerate(joints):
            out[frame, k] = tuple(joint.PositionWorld)
    return time.perf_counter() - start, [j.Name for j in joints], out


def offset_free(tracks) -> np.ndarray:
    """Our positions ``(T, K, 3)`` under bvhio's convention (position channels replace OFFSET).

    Only valid when the joints with position channels are roots, as in every file used here.
    """
    meta = tracks.meta
    positions = tracks.positions.copy()
    has_position = [any(c.endswith("position") for c in ch) for ch in meta["channels"]]
    for k, parent in enumerate(meta["parents"]):
        if has_position[k] and parent >= 0:
            raise ValueError(f"{tracks.path}: non-root joint with position channels")
    root_of = np.arange(len(tracks.names))
    for k, parent in enumerate(meta["parents"]):
        if parent >= 0:
            root_of[k] = root_of[parent]
    for k in range(len(tracks.names)):
        r = root_of[k]
        if has_position[r]:
            positions[:, k] -= meta["offsets"][r]
    return positions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default=os.environ.get("MOTIONPRIOR_DATA", "../shared"),
                        help="the shared data folder (default: $MOTIONPRIOR_DATA or ../shared)")
    parser.add_argument("--repeat", type=int, default=3, help="best of N for our reader")
    args = parser.parse_args()
    root = Path(args.data) / "mocap" / "cmu"
    if not root.is_dir():
        sys.exit(f"no data at {root}; set MOTIONPRIOR_DATA")

    header = (f"{'file':32s} {'frames':>6s} {'joints':>6s} {'ours s':>8s} {'bvhio s':>8s} "
              f"{'speedup':>8s} {'max diff':>10s} {'max diff*':>10s}")
    print(header)
    print("-" * len(header))
    total_ours = total_bvhio = 0.0
    for name in FILES:
        path = root / name
        ours_s, tracks = time_ours(path, args.repeat)
        bvhio_s, names, theirs = run_bvhio(path)
        index = [tracks.names.index(n) for n in names]
        diff = np.linalg.norm(tracks.positions[:, index] - theirs, axis=-1).max()
        diff_conv = np.linalg.norm(offset_free(tracks)[:, index] - theirs, axis=-1).max()
        total_ours += ours_s
        total_bvhio += bvhio_s
        print(f"{name:32s} {tracks.positions.shape[0]:6d} {len(names):6d} {ours_s:8.3f} "
              f"{bvhio_s:8.2f} {bvhio_s / ours_s:7.0f}x {diff:10.2e} {diff_conv:10.2e}")
    print("-" * len(header))
    print(f"{'total':32s} {'':6s} {'':6s} {total_ours:8.3f} {total_bvhio:8.2f} "
          f"{total_bvhio / total_ours:7.0f}x")
    print("max diff: largest joint distance, file units (cm for DAZ/CC_Base, CMU units otherwise).")
    print("max diff*: the same with bvhio's convention (root position channels replace the "
          "root OFFSET).")


if __name__ == "__main__":
    main()
