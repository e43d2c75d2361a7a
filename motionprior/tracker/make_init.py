"""Make a tracker init file from a MediaPipe pose file or from points typed on the command line.

Examples::

    python -m motionprior.tracker.make_init --from-mediapipe clip.mediapipe_pose_full.json \\
        --frame 0 --out init.json --video clip.mp4 --png init.png
    python -m motionprior.tracker.make_init --points "pelvis=160,120 neck=160,60" --out init.json

The init file format is described in :mod:`motionprior.tracker.init`. With ``--video`` (or
``--image``) a PNG of the points over that frame is written too: given points green,
points filled in from body proportions orange.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from ..errors import MotionPriorError
from ..io.video import read_frame
from ..skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS
from .init import complete_pose, draw_init, init_from_array, init_from_keypoints, read_init, write_init

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_POINT = re.compile(rf"^([a-z_]+)=({_NUM}),({_NUM})$")


def parse_points(text: str) -> np.ndarray:
    """``"pelvis=160,120 neck=160,60"`` (spaces or ``;`` between points) -> ``(20, 2)`` pixels, NaN elsewhere.

    Example:
        >>> parse_points("pelvis=160,120; neck=160,60")[[0, 2]].tolist()
        [[160.0, 120.0], [160.0, 60.0]]
    """
    points = np.full((NUM_JOINTS, 2), np.nan)
    tokens = [t for t in re.split(r"[\s;]+", text.strip()) if t]
    if not tokens:
        raise MotionPriorError('--points: no points given; expected e.g. "pelvis=160,120 neck=160,60"')
    for tok in tokens:
        m = _POINT.match(tok)
        if not m:
            raise MotionPriorError(f"--points: cannot read {tok!r}; expected name=u,v in pixels, e.g. pelvis=160,120")
        name = m.group(1)
        if name not in JOINT_INDEX:
            raise MotionPriorError(f"--points: unknown point name {name!r}; valid names are {list(JOINT_NAMES)}")
        if not np.isnan(points[JOINT_INDEX[name], 0]):
            raise MotionPriorError(f"--points: point {name!r} is given twice")
        points[JOINT_INDEX[name]] = float(m.group(2)), float(m.group(3))
    return points


def read_image(path: str | Path) -> np.ndarray:
    """An image file as ``(H, W, 3)`` uint8 RGB."""
    import cv2

    path = Path(path)
    if not path.is_file():
        raise MotionPriorError(f"{path}: image not found")
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise MotionPriorError(f"{path}: OpenCV cannot read it as an image")
    return np.ascontiguousarray(img[..., ::-1])


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m motionprior.tracker.make_init",
        description="Write a tracker init file (JSON: frame and body points in pixels) and "
                    "optionally a PNG of it over the video frame.",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--from-mediapipe", "--from-keypoints", dest="from_mediapipe", metavar="FILE",
                     help="a 2D keypoints file: MediaPipe Pose JSON, motionprior's detections.json, COCO, "
                          "AlphaPose or MMPose keypoints JSON, OpenPose JSON (a file or a folder of per-frame "
                          "files), or a VideoPose3D .npz")
    src.add_argument("--points", metavar="TEXT",
                     help='points as "name=u,v name=u,v ..." in pixels, e.g. "pelvis=160,120 neck=160,60"; '
                          f"names: {' '.join(JOINT_NAMES)}")
    p.add_argument("--frame", type=int, default=0, help="0-based video frame of the points (default 0)")
    p.add_argument("--out", required=True, metavar="JSON", help="the init file to write")
    p.add_argument("--min-confidence", type=float, default=0.5,
                   help="with --from-mediapipe: drop points less confident than this (default 0.5)")
    p.add_argument("--complete", action="store_true",
                   help="write all 20 points, filling the missing ones from body proportions")
    frame_src = p.add_mutually_exclusive_group()
    frame_src.add_argument("--video", metavar="VIDEO", help="the video; its frame --frame is drawn under the points")
    frame_src.add_argument("--image", metavar="IMAGE", help="an image of that frame to draw on instead of --video")
    p.add_argument("--png", metavar="PNG", help="the picture to write (default: --out with .png)")
    return p


def run(args: argparse.Namespace) -> list[Path]:
    """Do what the parsed command line asks; returns the files written."""
    if args.frame < 0:
        raise MotionPriorError(f"--frame must be a non-negative integer; got {args.frame}")
    image = None
    if args.video:
        image = read_frame(args.video, args.frame)
    elif args.image:
        image = read_image(args.image)
    image_size = None if image is None else image.shape[:2]

    if args.from_mediapipe:
        from ..io.keypoint_formats import load_keypoints

        kp = load_keypoints(args.from_mediapipe)
        if image_size is not None and kp.image_size is not None and tuple(image_size) != kp.image_size:
            raise MotionPriorError(
                f"{args.video or args.image}: frame is {image_size[1]} x {image_size[0]} (width x height) "
                f"but {args.from_mediapipe} is for {kp.width} x {kp.height}"
            )
        image_size = kp.image_size or image_size
        init = read_init(init_from_keypoints(kp, args.frame, args.min_confidence), image_size)
    else:
        init = init_from_array(parse_points(args.points), args.frame, image_size)

    points = init.points
    if args.complete or image is not None:
        if int(init.given.sum()) >= 2:
            full = complete_pose(init.points)
        elif args.complete:
            raise MotionPriorError(f"--complete needs at least 2 points; got {int(init.given.sum())}")
        else:
            full = init.points
        if args.complete:
            points = full
    written = [write_init(args.out, points, init.frame)]
    if image is not None:
        png = Path(args.png) if args.png else Path(args.out).with_suffix(".png")
        written.append(draw_init(image, full, png, given=init.given, polygons=_patches(full)))
    return written


def _patches(points):
    """The tracker's 14 patch outlines for a complete initial pose, or None if it is degenerate."""
    import torch

    from .body import constants_from_points, fit_parameters, part_polygons

    if not np.isfinite(points).all():
        return None
    pose = torch.as_tensor(points, dtype=torch.float64)
    try:
        const = constants_from_points(pose)
    except MotionPriorError:
        return None
    return part_polygons(fit_parameters(pose, const), const).numpy()


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.png and not (args.video or args.image):
        parser.error("--png needs --video or --image (the frame to draw on)")
    try:
        written = run(args)
    except MotionPriorError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 2
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
