"""The ``motionprior`` command: ``reconstruct``, ``lift``, ``demo``, ``fit-prior``, ``track``, ``detect``, ``make-init``.

Every command has ``--help``. Bad input prints ``error: ...`` naming the file and the problem
and exits with status 2; nothing is left half-written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import MotionPriorError


def _options(pairs: list[str], what: str) -> dict:
    """``["key=value", ...]`` -> dict, values parsed as YAML scalars (numbers, booleans, lists)."""
    import yaml

    out = {}
    for p in pairs:
        if "=" not in p:
            raise MotionPriorError(f"{what} options are key=value; got {p!r}")
        k, v = p.split("=", 1)
        out[k.strip()] = yaml.safe_load(v)
    return out


def _exists(path: str, what: str) -> Path:
    p = Path(path)
    if not p.exists():
        raise MotionPriorError(f"{what} {p}: no such file")
    return p


def _detections(args, frames):
    """The ``--detections`` file, cut to the frames read (``--max-frames``), or ``None``."""
    if not args.detections:
        return None
    from dataclasses import replace

    from .io.keypoint_formats import load_keypoints

    kp = load_keypoints(_exists(args.detections, "detections file"))
    if args.max_frames is not None and kp.num_frames > len(frames):
        kp = replace(kp, points=kp.points[: len(frames)], confidence=kp.confidence[: len(frames)])
    return kp


def _camera(args, image_size):
    """The camera of ``--camera``, ``--focal`` / ``--fov``, ``--pitch`` and ``--roll`` for frames of
    ``image_size = (W, H)`` (``None`` where unknown)."""
    import math

    from .camera import OrthographicCamera, PinholeCamera

    focal, fov = getattr(args, "focal", None), getattr(args, "fov", None)
    pitch, roll = getattr(args, "pitch", None), getattr(args, "roll", None)
    tilt = {k: (None if v is None else math.radians(v)) for k, v in (("pitch", pitch), ("roll", roll))}
    if focal is not None and fov is not None:
        raise MotionPriorError("give --focal or --fov, not both")
    if getattr(args, "camera", "pinhole") == "orthographic":
        if focal is not None or fov is not None or getattr(args, "subject_height", None) is not None:
            raise MotionPriorError("--focal, --fov and --subject-height need --camera pinhole")
        return OrthographicCamera(**tilt)
    if image_size is None:
        if focal is not None or fov is not None:
            raise MotionPriorError("--focal / --fov need the image size: these keypoints do not state it (give --video)")
        return None
    if fov is not None:
        return PinholeCamera.from_fov(image_size, fov, **tilt)
    return PinholeCamera(image_size, focal=focal, **tilt)


def _camera_options(p) -> None:
    """The options of every command that lifts to 3D."""
    p.add_argument("--camera", choices=("pinhole", "orthographic"), default="pinhole",
                   help="pinhole (default: absolute depth, a metric path on the floor; the focal length and the "
                        "tilt estimated unless given) or the paper's orthographic camera")
    p.add_argument("--focal", type=float, default=None, metavar="PX", help="the focal length in pixels, if known")
    p.add_argument("--fov", type=float, default=None, metavar="DEG",
                   help="the horizontal field of view in degrees, if known (instead of --focal)")
    p.add_argument("--pitch", type=float, default=None, metavar="DEG",
                   help="the camera's known pitch in degrees (positive looking down); default: estimated")
    p.add_argument("--roll", type=float, default=None, metavar="DEG", help="the camera's known roll in degrees")
    p.add_argument("--subject-height", type=float, default=None, metavar="M",
                   help="the person's standing height in metres, if known (sets the absolute size)")


def cmd_reconstruct(args) -> None:
    from .io.video import read_video
    from .outputs import check_writable, render_views, write_outputs
    from .pipeline import reconstruct_video
    from .prior import SnippetPrior
    from .tracker.init import read_init

    video = _exists(args.video, "video")
    init_path = _exists(args.init, "init file")
    prior = SnippetPrior.load(_exists(args.prior, "prior"))
    out = check_writable(args.out)
    frames, fps = read_video(video, max_frames=args.max_frames)
    init = read_init(init_path, frames.shape[1:3])   # checks the init against the frame size
    camera = _camera(args, (frames.shape[2], frames.shape[1]))
    res = reconstruct_video(frames, init, prior, tracker=_options(args.tracker, "--tracker"),
                            solver=_options(args.solver, "--solver"), feedback=not args.no_feedback,
                            progress=not args.quiet, fps=fps, detections=_detections(args, frames),
                            camera=camera, subject_height=args.subject_height)
    views = render_views(res, frames)
    paths = write_outputs(out, res, frames, fps, rendered=views)
    if args.tensorboard:
        _log(args.tensorboard, res, views)
        paths["tensorboard"] = Path(args.tensorboard)
    print(f"tracked {res.track.num_frames} frames in {res.seconds[0]:.1f} s, reconstructed in {res.seconds[1]:.1f} s; "
          f"mean 2D confidence {res.diagnostics.confidence.mean():.2f}, reprojection "
          f"{float(res.diagnostics.reprojection_px.mean()):.1f} px; {_camera_line(res.reconstruction)}")
    for name, p in paths.items():
        print(f"  {name:<12} {p}")


def _lift_video(path: str, kp) -> tuple:
    """``(frames, fps)`` of ``--video`` for a lift: its first ``kp.num_frames`` frames, which
    must exist and match the keypoints' frame size where the file states one."""
    from .io.video import read_video

    frames, fps = read_video(_exists(path, "video"), max_frames=kp.num_frames)
    if len(frames) < kp.num_frames:
        raise MotionPriorError(f"video {path} has {len(frames)} frames, but the keypoints have {kp.num_frames}; "
                               "row t of the keypoints must be video frame t")
    if kp.image_size is not None and tuple(frames.shape[1:3]) != kp.image_size:
        raise MotionPriorError(f"video {path} is {frames.shape[2]}x{frames.shape[1]} px, but the keypoints are "
                               f"for {kp.width}x{kp.height}")
    return frames, fps


def cmd_lift(args) -> None:
    from dataclasses import replace

    from .io.keypoint_formats import load_keypoints, load_people
    from .outputs import check_writable
    from .pipeline import lift_keypoints
    from .prior import SnippetPrior

    source = _exists(args.keypoints, "keypoints")
    prior = SnippetPrior.load(_exists(args.prior, "prior"))
    out = check_writable(args.out)
    if args.all_people and args.box:
        raise MotionPriorError("--all-people lifts everyone; --box picks one person: give one of them")
    if args.all_people:
        people = load_people(source, fps=args.fps, first_image_id=args.first_image_id, entry=args.entry,
                             track_ids=not args.ignore_track_ids, layout=args.layout)
        if not people:
            raise MotionPriorError(f"{source}: nobody is seen in 11 frames or more")
    else:
        people = [load_keypoints(source, fps=args.fps, first_image_id=args.first_image_id,
                                 box=_box(args.box) if args.box else None, frame=args.frame, entry=args.entry,
                                 track_ids=not args.ignore_track_ids, layout=args.layout)]
    frames, video_fps = _lift_video(args.video, people[0]) if args.video else (None, None)
    if frames is not None and people[0].width is None:  # the video says how big the frames are
        people = [replace(kp, width=int(frames.shape[2]), height=int(frames.shape[1])) for kp in people]
    size = None if people[0].width is None else (people[0].width, people[0].height)
    camera = _camera(args, size)
    fps = people[0].fps or video_fps
    if fps is None and not args.quiet:
        print(f"{source} does not state its frame rate; lifting at the prior's {prior.layout.fps:g} frames/s (--fps)")
    for k, kp in enumerate(people):
        lift = lift_keypoints(kp, prior, solver=_options(args.solver, "--solver"), min_confidence=args.min_confidence,
                              fps=fps, undo_swaps=not args.keep_labels, camera=camera,
                              subject_height=args.subject_height)
        folder = out / f"person_{k}" if args.all_people else out
        paths = _write_lift(folder, lift, frames, video_fps)
        _report_lift(lift, kp.num_frames, args.min_confidence, paths, f"person {k}: " if args.all_people else "")


def _camera_line(res) -> str:
    """The fitted camera in words, for a command's report."""
    import math

    cam = res.camera
    if cam is None or cam.model != "pinhole":
        return "orthographic camera"
    est = lambda name: " (estimated)" if name in cam.estimated else ""
    return (f"camera: focal {cam.focal:.0f} px{est('focal')}, pitch {math.degrees(cam.pitch):.1f} deg{est('pitch')}, "
            f"roll {math.degrees(cam.roll):.1f} deg{est('roll')}, {cam.height:.2f} m above the ground")


def _report_lift(lift, num_frames: int, min_confidence: float, paths: dict, who: str = "") -> None:
    import numpy as np

    rows, used = lift.frames, lift.confidence >= min_confidence
    swapped = ", ".join(f"{name} in {int(f.sum())}" for name, f in lift.swaps.items() if f.any()) or "none"
    print(f"{who}lifted frames {rows[0]}-{rows[-1]} of {num_frames} ({int(used.any(1).sum())} with a point at "
          f"confidence >= {min_confidence:g}) at {lift.fps:g} frames/s in {lift.seconds:.1f} s; mean inlier "
          f"probability of the points used {float(lift.reconstruction.inlier_prob.numpy()[used].mean()):.2f}; "
          f"left/right swaps undone: {swapped}; reprojection {float(np.nanmean(lift.diagnostics.reprojection_px)):.1f} px")
    print(f"{who}{_camera_line(lift.reconstruction)}")
    for name, p in paths.items():
        print(f"  {name:<12} {p}")


def _write_lift(out: Path, lift, frames, video_fps) -> dict:
    """The files of one lift (:func:`~motionprior.pipeline.lift_keypoints`) in ``out``: the 3D
    files and the summary, and with the video's ``frames`` the overlay, turntable and preview."""
    from .outputs import floor_plan, level_joints, make_output_folder, render_keypoint_views, write_motion, write_preview
    from .viz.skeleton3d import save_figure, summary_figure

    res, d, rows = lift.reconstruction, lift.diagnostics, lift.frames
    level = level_joints(res)  # the views stand on a level floor whatever the camera's tilt
    pts, conf = lift.points2d, lift.confidence
    fig = summary_figure(level, res.joint_std.numpy(), pts, conf, lift.fps)
    plan = floor_plan(res, lift.fps)
    views = render_keypoint_views(frames[rows], pts, conf, level, rows) if frames is not None else None
    out = make_output_folder(out)
    paths = write_motion(out, res, lift.fps, frames=rows, confidence=d.confidence, reprojection_px=d.reprojection_px,
                         joint_std_mm=d.joint_std_mm, inlier=d.inlier)
    save_figure(fig, out / "summary.png")
    paths["summary"] = out / "summary.png"
    save_figure(plan, out / "floor_plan.png")
    paths["floor_plan"] = out / "floor_plan.png"
    if views is not None:
        from .io.video import write_video

        paths["overlay"] = write_video(out / "overlay.mp4", views["overlay"], video_fps)
        paths["turntable"] = write_video(out / "turntable.mp4", views["turntable"], video_fps)
        paths["preview"] = write_preview(out / "preview.jpg", views["overlay"], views["turntable"])
    return paths


def _log(log_dir: str, res, views: dict) -> None:
    """Scalars per frame and per snippet, the chosen components, overlay and 3D pose images
    (``views``: :func:`~motionprior.outputs.render_views`)."""
    import numpy as np
    from torch.utils.tensorboard import SummaryWriter

    rec, d = res.reconstruction, res.diagnostics
    writer = SummaryWriter(log_dir=log_dir)
    try:
        for i, f in enumerate(res.frames):
            for name, v in (("confidence", d.confidence[i]), ("reprojection_px", d.reprojection_px[i]),
                            ("joint_std_mm", d.joint_std_mm[i]), ("inlier", d.inlier[i])):
                if np.isfinite(v):
                    writer.add_scalar(f"frame/{name}", float(v), int(f))
        for n, (obj, comp) in enumerate(zip(rec.snippet_log_posterior.tolist(), rec.component.tolist())):
            writer.add_scalar("snippet/log_posterior", obj, n)
            writer.add_scalar("snippet/component", comp, n)
        writer.add_histogram("snippet/components", rec.component, 0)
        over, turn = views["overlay"], views["turntable"]
        for i in np.linspace(0, len(over) - 1, min(4, len(over))).astype(int):
            writer.add_image("images/overlay", over[i], int(res.frames[i]), dataformats="HWC")
            writer.add_image("images/pose3d", turn[i], int(res.frames[i]), dataformats="HWC")
    finally:
        writer.close()


def cmd_demo(args) -> None:
    from .demo import run_demo

    opts = _options(args.overrides, "demo")
    known = {"data", "out", "frames", "components", "yaw_deg"}
    bad = sorted(set(opts) - known)
    if bad:
        raise MotionPriorError(f"unknown demo options {bad}; valid: {sorted(known)}")
    r = run_demo(out=opts.get("out", args.out), data=str(opts.get("data", "synthetic")),
             frames=int(opts.get("frames", 90)), components=int(opts.get("components", 16)),
             yaw_deg=float(opts.get("yaw_deg", 70.0)), progress=not args.quiet)
    print(r.summary())


def cmd_track(args) -> None:
    from .io.video import read_video
    from .outputs import check_writable
    from .prior import SnippetPrior
    from .io.video import write_video
    from .tracker import track
    from .viz.overlay import draw_track

    frames, fps = read_video(_exists(args.video, "video"), max_frames=args.max_frames)
    prior = SnippetPrior.load(_exists(args.prior, "prior")) if args.prior else None
    out = check_writable(args.out)
    tr = track(frames, str(_exists(args.init, "init file")), prior=prior, progress=not args.quiet, fps=fps,
               detections=_detections(args, frames), **_options(args.tracker, "--tracker"))
    for p in (tr.save(out / "track.npz"), tr.save(out / "track.json"),
              write_video(out / "overlay.mp4", draw_track(frames, tr), fps)):
        print(f"  {p}")


def cmd_detect(args) -> None:
    import numpy as np

    from .atomic import atomic_write_json
    from .detect import detect_video
    from .io.keypoints2d import points_json
    from .io.video import read_video
    from .outputs import check_writable
    from .tracker.init import init_from_keypoints

    box = _box(args.box) if args.box else None
    frames, fps = read_video(_exists(args.video, "video"), max_frames=args.max_frames)
    if not 0 <= args.frame < len(frames):
        raise MotionPriorError(f"--frame {args.frame} is outside {args.video}, which has {len(frames)} frames "
                               f"(0..{len(frames) - 1})")
    out = check_writable(args.out)
    prior = None
    if args.prior:  # a bad checkpoint is found before the detection runs
        from .prior import SnippetPrior

        prior = SnippetPrior.load(_exists(args.prior, "prior"))
    kp = detect_video(frames, progress=not args.quiet, box=box, start=args.frame if box is not None else 0)
    init = init_from_keypoints(kp, frame=args.frame, min_confidence=args.min_confidence)
    doc = points_json(kp.points, kp.confidence, range(kp.num_frames), (kp.height, kp.width), fps,
                      detector="mediapipe pose 0.10.21 (pose_landmark_full)")
    written = [atomic_write_json(out / "detections.json", doc), atomic_write_json(out / "init.json", init, indent=1)]
    print(f"detected a person in {int(np.isfinite(kp.points).all(-1).any(-1).sum())} of {kp.num_frames} frames")
    for p in written:
        print(f"  {p}")
    if prior is not None:  # the same lift as `motionprior lift detections.json --video VIDEO`
        from .pipeline import LIFT_MIN_CONFIDENCE, lift_keypoints

        lift = lift_keypoints(kp, prior, fps=fps, camera=_camera(args, (frames.shape[2], frames.shape[1])),
                              subject_height=args.subject_height)
        _report_lift(lift, kp.num_frames, LIFT_MIN_CONFIDENCE, _write_lift(out, lift, frames, fps))


def _box(text: str) -> list[float]:
    try:
        box = [float(v) for v in text.split(",")]
    except ValueError:
        box = []
    if len(box) != 4:
        raise MotionPriorError(f"--box must be four numbers x0,y0,x1,y1 in pixels; got {text!r}")
    return box


def _repo_file(*parts: str) -> Path:
    p = Path(__file__).resolve().parent.parent.joinpath(*parts)
    if not p.exists():
        raise MotionPriorError(f"{p} not found: fit-prior runs the repository's train/ script "
                               "(install motionprior from its source tree with pip install -e .)")
    return p


def cmd_fit_prior(args) -> None:
    import runpy

    script = _repo_file("train", "fit_prior.py")
    argv = sys.argv
    sys.argv = [str(script), *args.overrides]
    try:
        runpy.run_path(str(script), run_name="__main__")
    finally:
        sys.argv = argv


def _video_options(p, tracker_help: str = "tracker options (TrackerConfig)") -> None:
    """The options of every command that reads a video."""
    p.add_argument("--max-frames", type=int, default=None, help="stop after this many frames")
    p.add_argument("--tracker", nargs="*", default=[], metavar="KEY=VALUE", help=tracker_help)
    p.add_argument("--detections", default=None, metavar="FILE",
                   help="2D detections of every frame for the tracker to favour: MediaPipe Pose JSON, "
                        "detections.json of `motionprior detect`, COCO / AlphaPose / MMPose keypoints JSON, an "
                        "OpenPose folder or a VideoPose3D .npz (every format `motionprior lift` reads)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="motionprior", description="Bayesian 3D human motion from single-camera video.")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("reconstruct", help="video + frame-1 init -> 2D track, 3D motion, BVH, videos, plot",
                       description="Track a video from its frame-1 init, reconstruct the 3D motion and write "
                                   "track.npz/json, motion3d.npz/json, motion.bvh, overlay.mp4, turntable.mp4 "
                                   "and summary.png to --out.")
    r.add_argument("video", help="a video file or a folder of frames")
    r.add_argument("--init", required=True, help='init JSON: {"frame": 0, "points": {"pelvis": [u, v], ...}}')
    r.add_argument("--prior", required=True, help="a SnippetPrior checkpoint (motionprior fit-prior)")
    r.add_argument("--out", required=True, help="output folder")
    _video_options(r)
    r.add_argument("--no-feedback", action="store_true", help="track without the prior's 3D feedback")
    r.add_argument("--solver", nargs="*", default=[], metavar="KEY=VALUE", help="reconstruction options (ReconstructConfig)")
    _camera_options(r)
    r.add_argument("--tensorboard", default=None, metavar="DIR",
                   help="also log per-frame and per-snippet scalars, components and images to DIR")
    r.set_defaults(run=cmd_reconstruct)
    li = sub.add_parser("lift", help="2D keypoints (COCO, AlphaPose, MMPose, OpenPose, VideoPose3D, MediaPipe) -> 3D "
                                     "motion and BVH",
                        description="Lift a 2D detector's keypoints to 3D without tracking; write motion3d.npz, "
                                    "motion3d.json, motion.bvh and summary.png to --out (with --video also "
                                    "overlay.mp4, turntable.mp4 and preview.jpg).")
    li.add_argument("keypoints", help="motionprior detections.json / track.json, MediaPipe Pose JSON, COCO keypoints "
                                      "JSON (results, AlphaPose results or annotations; COCO-17, Halpe-26, "
                                      "COCO-WholeBody, Halpe-136), MMPose predictions JSON, an OpenPose folder of "
                                      "*_keypoints.json, or a VideoPose3D .npz (data_2d_custom_*.npz or Detectron2's)")
    li.add_argument("--prior", required=True, help="a SnippetPrior checkpoint (motionprior fit-prior)")
    li.add_argument("--out", required=True, help="output folder")
    li.add_argument("--fps", type=float, default=None,
                    help="the keypoints' frame rate, for files that do not state it (default: --video's, "
                         "else the prior's)")
    li.add_argument("--video", default=None,
                    help="the video the keypoints are of: also write overlay.mp4, turntable.mp4 and preview.jpg")
    li.add_argument("--min-confidence", type=float, default=0.2,
                    help="points below this count as missing (default 0.2)")
    li.add_argument("--box", default=None, metavar="X0,Y0,X1,Y1",
                    help="files with several people: follow the one with the most keypoints in this box at --frame")
    li.add_argument("--frame", type=int, default=0, help="the frame of --box (default 0)")
    li.add_argument("--all-people", action="store_true",
                    help="files with several people: lift everyone seen in 11 frames or more, each to "
                         "--out/person_K (the most frames first)")
    li.add_argument("--first-image-id", type=int, default=None,
                    help="COCO files: the image id of frame 0 (default: the smallest id in the file)")
    li.add_argument("--ignore-track-ids", action="store_true",
                    help="files with several people and the detector's own track ids (AlphaPose --pose_track, "
                         "MMPose track_id, OpenPose --tracking): follow people by distance instead of by id")
    li.add_argument("--layout", default=None,
                    help=".npy keypoint arrays (T, L, 2 or 3): their keypoint order, e.g. coco or h36m (needed for 17 "
                         "keypoints)")
    li.add_argument("--entry", default=None,
                    help="VideoPose3D dataset files with several videos: the one to lift")
    li.add_argument("--keep-labels", action="store_true",
                    help="lift the left/right labels as given (by default frames where the detector swapped the "
                         "arms or legs are relabelled first)")
    li.add_argument("--solver", nargs="*", default=[], metavar="KEY=VALUE", help="reconstruction options (ReconstructConfig)")
    _camera_options(li)
    li.add_argument("--quiet", action="store_true")
    li.set_defaults(run=cmd_lift)
    d = sub.add_parser("demo", help="the whole system on a held-out motion (built-in data; data=cmu for CMU)",
                       description="Generate motions, fit a prior, render a held-out motion, track it from its "
                                   "true frame-1 points, reconstruct it, print the errors and write every output. "
                                   "Options as key=value: data=synthetic|cmu, out=DIR, frames=N, components=K, yaw_deg=D (the angle between the motion's travel and the line of sight).")
    d.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    d.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    d.add_argument("--quiet", action="store_true")
    d.set_defaults(run=cmd_demo)
    f = sub.add_parser("fit-prior", help="train a prior (train/fit_prior.py; Hydra overrides)", add_help=False,
                       description="Runs train/fit_prior.py with Hydra overrides, e.g. data=cmu checkpoint=out/prior.pt.")
    f.add_argument("overrides", nargs=argparse.REMAINDER)
    f.set_defaults(run=cmd_fit_prior)
    t = sub.add_parser("track", help="only the 2D tracker: writes track.npz/json and overlay.mp4")
    t.add_argument("video")
    t.add_argument("--init", required=True)
    t.add_argument("--prior", default=None, help="a SnippetPrior checkpoint: turns on the 3D feedback")
    t.add_argument("--out", required=True)
    _video_options(t)
    t.set_defaults(run=cmd_track)
    e = sub.add_parser("detect", help="MediaPipe 2D detection (motionprior[detect]): init.json, detections, optional lift",
                       description="Detect the 20 body points in every frame with MediaPipe Pose; write "
                                   "detections.json and a frame-1 init.json, and with --prior lift the detections "
                                   "as `motionprior lift` does (motion3d.npz, motion3d.json, motion.bvh, summary.png, "
                                   "overlay.mp4, turntable.mp4, preview.jpg).")
    e.add_argument("video")
    e.add_argument("--out", required=True)
    e.add_argument("--frame", type=int, default=0, help="frame of the init file")
    e.add_argument("--box", default=None, metavar="X0,Y0,X1,Y1",
                   help="pixels around the person to detect at --frame, for videos with several people: "
                        "detection starts there and follows that person (earlier frames are left empty)")
    e.add_argument("--min-confidence", type=float, default=0.5,
                   help="the init's points: those at least this confident (the lift uses lift's 0.2)")
    e.add_argument("--prior", default=None, help="a SnippetPrior checkpoint: also lift the detections to 3D")
    _camera_options(e)
    e.add_argument("--max-frames", type=int, default=None)
    e.add_argument("--quiet", action="store_true")
    e.set_defaults(run=cmd_detect)
    m = sub.add_parser("make-init", help="write a frame-1 init JSON from detector output or typed points",
                       add_help=False)
    m.add_argument("args", nargs=argparse.REMAINDER)
    m.set_defaults(run=None)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["make-init"]:
        from .tracker.make_init import main as make_init

        return make_init(argv[1:])
    if argv[:1] == ["fit-prior"]:  # Hydra parses the rest, --help included
        args = argparse.Namespace(overrides=argv[1:], run=cmd_fit_prior)
    else:
        args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except MotionPriorError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
