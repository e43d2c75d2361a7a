"""The 2D tracker against Lucas-Kanade and its ablations; one table.

    python benchmarks/tracker.py [--prior PRIOR.pt] [--frames 100] [--skip CASE ...]

Cases:
1. synthetic renders (held-out motions, ~300 px body height) of the paper's three kinds:
   waving one arm, both arms toward the camera (foreshortening), walking sideways;
   per case the mean 2D error (px), the share of points within 10 px, the drift (error over the
   last 10 frames minus the first 10) and the first frame where a point is lost (> 30 px);
2. JHMDB ``goalkeeping`` ($MOTIONPRIOR_DATA) against its human-made joints: the median error
   as a share of body height and PCK@0.2 of the torso diameter, the init from the annotation of
   frame 0 (the points JHMDB lacks are filled from body proportions); the shipped MediaPipe
   pseudo-labels are scored the same way, as a reference for what a modern detector gets under
   this annotation's conventions (it is not a tracker: it sees every frame afresh), and the
   full tracker is also run with them as detections to favour (beyond the paper); each
   method's PCK minus the full tracker's comes with a 95 % interval from resampling the frames
   (the same draws for all methods);
3. frames per second at 320x240 and 640x480;
4. (beyond the issue) a real sideways walk, ``sports2d_demo`` frames 80-129 ($MOTIONPRIOR_DATA;
   needs ``motionprior[detect]``): a woman about 380 px tall walks across the frame while a
   man stands in the background. The init is MediaPipe's frame 80 on a box around her
   (``detect_video(box=...)``), and the reference is MediaPipe's points on that crop
   (a detector, not ground truth): the share of its confident points (>= 0.8) more than 0.1
   body heights from the track, overall and for the arms and legs (elbow to hand, knee to toe);
5. (beyond the issue) ``taiji`` ($MOTIONPRIOR_DATA): a man doing tai chi in a 1280x720 video,
   412 frames tracked as three windows of up to 150 frames, each from the shipped MediaPipe
   pseudo-labels of its first frame; the reference is those labels (a detector, not ground
   truth): the share of confident points (>= 0.8) more than 0.1 body heights from the track,
   per window and over all, with a 95 % interval of each method's share minus the full
   tracker's from resampling the frames.

Methods: the full tracker (multi-frame templates, support maps, 3D feedback from the prior),
the tracker with a single-frame template (Ju et al.), without support maps, without 3D
feedback, without the limb-angle search (beyond the paper), with the optical flow's
prediction of the arms (beyond the paper; ``flow_weight``, off by default), and OpenCV's
pyramidal Lucas-Kanade tracking of the initial points.
Without ``--prior`` a prior is fitted on built-in synthetic motions for the synthetic cases (the
cases are held out) and, for JHMDB, on the CMU motion capture in $MOTIONPRIOR_DATA (real motion
for real video).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import cv2
import numpy as np

from motionprior import PriorConfig, SnippetLayout, SnippetPrior, snippets_from_motions
from motionprior.io.keypoints2d import JHMDB_BODY_INDEX, JHMDB_JOINTS, jhmdb_to_body, load_jhmdb_joints, load_mediapipe_json
from motionprior.io.video import read_video
from motionprior.synth import generate_dataset, generate_motion
from motionprior.synth.video import render_video
from motionprior.tracker import track
from motionprior.tracker.init import complete_pose

METHODS = {
    "full": dict(),
    "single_frame_template": dict(template_frames=1, anchor_weight=0.0),
    "no_support_maps": dict(support_maps=False),
    "no_3d_feedback": dict(feedback_weight=0.0),
    "no_limb_search": dict(limb_search_steps=0),
    "with_optical_flow": dict(flow_weight=1.0),   # beyond the paper, off by default
}


def lucas_kanade(frames: np.ndarray, init: np.ndarray) -> np.ndarray:
    """OpenCV pyramidal LK of the initial points, frame to frame: ``(T, J, 2)`` pixels."""
    grey = [cv2.cvtColor(f, cv2.COLOR_RGB2GRAY) for f in frames]
    pts = [init.astype(np.float32)]
    for a, b in zip(grey[:-1], grey[1:]):
        nxt, ok, _ = cv2.calcOpticalFlowPyrLK(a, b, pts[-1].reshape(-1, 1, 2), None, winSize=(21, 21), maxLevel=3)
        nxt = nxt.reshape(-1, 2)
        nxt[ok[:, 0] == 0] = pts[-1][ok[:, 0] == 0]  # a lost point stays where it was
        pts.append(nxt)
    return np.stack(pts)


def facing_yaw(motion, turn: float = 0.0) -> float:
    """The yaw (radians) at which the person faces the camera in the first frame, plus ``turn``."""
    import torch

    from motionprior.camera import to_camera
    from motionprior.skeleton import JOINT_INDEX

    grid = torch.linspace(-np.pi, np.pi, 361)[:-1]
    hips = torch.as_tensor(motion.joints[0, [JOINT_INDEX["l_hip"], JOINT_INDEX["r_hip"]]]).double()
    cam = to_camera(hips.expand(len(grid), 2, 3), grid.double())
    across = cam[:, 0, 0] - cam[:, 1, 0]       # the person's left on the image right
    return float(grid[int(across.argmax())]) + turn


def synthetic_cases(frames: int, seed: int = 101):
    """The three held-out synthetic cases: (name, video)."""
    out = []
    wave = generate_motion("wave_one_arm", num_frames=frames, rng=np.random.default_rng(seed))
    out.append(("wave one arm", render_video(wave, theta=facing_yaw(wave, 0.3), image_size=(400, 400),
                                             body_height_px=300, seed=1)))
    reach = generate_motion("reach_toward_camera", num_frames=frames, rng=np.random.default_rng(seed + 1))
    out.append(("arms toward camera", render_video(reach, theta=facing_yaw(reach, 0.15), image_size=(400, 400),
                                                   body_height_px=300, seed=2)))
    walk = generate_motion("walk", num_frames=frames, rng=np.random.default_rng(seed + 2))
    d = walk.joints[-1, 0] - walk.joints[0, 0]
    theta = float(np.arctan2(d[2], d[0]))  # the walking direction along the image rows
    out.append(("walk sideways", render_video(walk, theta=theta, image_size=(420, 1100), body_height_px=300, seed=3)))
    return out


def _scores(pred: np.ndarray, truth: np.ndarray) -> dict:
    err = np.linalg.norm(pred - truth, axis=-1)
    lost = np.nonzero((err > 30).any(1))[0]
    return dict(mean=err.mean(), within10=100 * (err < 10).mean(), drift=err[-10:].mean() - err[:10].mean(),
                lost=int(lost[0]) if len(lost) else None, frames=len(err))


def _row(case, method, s, fps):
    lost = "never" if s["lost"] is None else str(s["lost"])
    return (f"| {case} | {method} | {s['mean']:.2f} | {s['within10']:.1f} | {s['drift']:+.2f} | {lost} "
            f"| {fps:.1f} |")


def every_method(frames, init, prior, extra: dict | None = None) -> dict[str, tuple[np.ndarray, float]]:
    """``{method: (points (T, J, 2), frames/s)}``: the tracker under every :data:`METHODS` entry,
    then under ``extra``'s options, then Lucas-Kanade."""
    out = {}
    for method, opts in {**METHODS, **(extra or {})}.items():
        tr = track(frames, init, prior=prior, **opts)
        out[method] = tr.points, tr.num_frames / tr.seconds
    t0 = time.perf_counter()
    lk = lucas_kanade(frames, init)
    out["lucas_kanade"] = lk, len(lk) / (time.perf_counter() - t0)
    return out


def run_synthetic(prior, frames: int) -> None:
    print("| case | method | mean error px | within 10 px % | drift px | first lost frame | frames/s |")
    print("|---|---|---|---|---|---|---|")
    for name, vid in synthetic_cases(frames):
        for method, (pts, fps) in every_method(vid.frames, vid.points2d[0], prior).items():
            print(_row(name, method, _scores(pts, vid.points2d), fps), flush=True)


def run_jhmdb(prior, root: Path) -> None:
    clip = root / "video" / "jhmdb_goalkeeping"
    if not clip.exists():
        print(f"\nJHMDB: skipped ({clip} not found; set MOTIONPRIOR_DATA)")
        return
    frames, _ = read_video(clip / "frames")
    gt = load_jhmdb_joints(clip / "joint_positions.yaml")                # (T, 15, 2)
    init = jhmdb_to_body(gt[:1])[0]
    init[0] = 0.5 * (gt[0, 5] + gt[0, 6])                                # pelvis between the hips
    init = complete_pose(init)
    idx = list(JHMDB_BODY_INDEX)
    height = gt[:, :, 1].max(1) - gt[:, :, 1].min(1)
    torso = np.linalg.norm(gt[:, 0] - 0.5 * (gt[:, 5] + gt[:, 6]), axis=-1)
    box = np.maximum(np.ptp(gt[:, :, 0], 1), np.ptp(gt[:, :, 1], 1))   # JHMDB's usual PCK scale
    print("\n| JHMDB goalkeeping (40 frames) | median error / body height % | PCK@0.2 torso % | PCK@0.2 box % "
          "| PCK torso minus full's, 95 % CI | frames/s |")
    print("|---|---|---|---|---|---|")
    labels = sorted((clip / "pseudo_labels").glob("*.mediapipe_pose_full.json"))
    mediapipe = load_mediapipe_json(labels[0]) if labels else None
    # beyond the paper: the detector's points as a second opinion
    extra = {"full + mediapipe detections": dict(detections=mediapipe)} if mediapipe is not None else None
    rows = [(m, pts, f"{fps:.1f}") for m, (pts, fps) in every_method(frames, init, prior, extra).items()]
    if mediapipe is not None:  # a detector's error under the same conventions: what the annotation allows
        rows.append(("mediapipe_pseudo_labels (reference)", mediapipe.points, "–"))
    errors = {}
    # frames resampled with replacement, the same draws for every method: a paired interval
    draws = np.random.default_rng(0).integers(0, len(gt), (2000, len(gt)))
    full_pck = None                                                      # rows start with "full"
    for method, pts, fps in rows:
        err = errors[method] = np.linalg.norm(pts[:, idx] - gt, axis=-1)   # (T, 15)
        med = 100 * np.nanmedian(err / height[:, None])
        hit = err <= 0.2 * torso[:, None]
        pck = 100 * hit[draws].mean((1, 2))                              # (2000,) resampled PCK
        pck_box = 100 * (err <= 0.2 * box[:, None]).mean()
        if method == "full":
            full_pck, ci = pck, "–"
        else:
            lo, hi = np.percentile(pck - full_pck, [2.5, 97.5])
            ci = f"{lo:+.1f} to {hi:+.1f}"
        print(f"| {method} | {med:.1f} | {100 * hit.mean():.1f} | {pck_box:.1f} | {ci} | {fps} |", flush=True)
    if mediapipe is not None:
        print("\nPCK@0.2 per JHMDB joint, full tracker / MediaPipe pseudo-labels:")
        for name, method in (("full", "full"), ("mediapipe", rows[-1][0])):
            pj = 100 * (errors[method] <= 0.2 * torso[:, None]).mean(0)
            print(f"  {name:<10}" + " ".join(f"{n} {v:.0f}" for n, v in zip(JHMDB_JOINTS, pj)))


def run_sideways(prior, root: Path, start: int = 80, frames: int = 50) -> None:
    from motionprior.detect import detect_video, detector_available
    from motionprior.skeleton import JOINT_INDEX

    video = root / "video" / "sports2d_demo" / "demo.mp4"
    if not video.is_file() or not detector_available():
        why = f"{video} not found" if not video.is_file() else "mediapipe is not installed (motionprior[detect])"
        print(f"\nsideways walk: skipped ({why})")
        return
    clip, _ = read_video(video, max_frames=start + frames)
    clip = clip[start:]
    ref = detect_video(clip, box=(1050, 480, 1450, 994))                 # the woman, not the man
    init = complete_pose(ref.points[0])
    height = np.nanmax(ref.points[..., 1], 1) - np.nanmin(ref.points[..., 1], 1)
    sure = (ref.confidence >= 0.8) & np.isfinite(ref.points).all(-1)
    limbs = {k: [JOINT_INDEX[f"{s}_{j}"] for s in "lr" for j in js]
             for k, js in (("arms", ("elbow", "wrist", "hand")), ("legs", ("knee", "ankle", "toe")))}
    print(f"\n| sports2d sideways walk (frames {start}-{start + frames - 1}) | far % | arms far % | legs far % "
          "| median px | frames/s |")
    print("|---|---|---|---|---|---|")
    rows = [(m, pts, f"{fps:.1f}") for m, (pts, fps) in every_method(clip, init, prior).items()]
    for method, pts, fps in rows:
        err = np.linalg.norm(pts - ref.points, axis=-1)
        far = (err > 0.1 * height[:, None]) & sure
        share = lambda idx: 100 * far[:, idx].sum() / max(1, sure[:, idx].sum())
        print(f"| {method} | {100 * far.sum() / sure.sum():.1f} | {share(limbs['arms']):.1f} | {share(limbs['legs']):.1f} "
              f"| {np.median(err[sure]):.1f} | {fps} |", flush=True)


def run_taiji(prior, root: Path, window: int = 150) -> None:
    video = root / "video" / "taiji" / "taiji.mp4"
    labels = root / "video" / "taiji" / "pseudo_labels" / "taiji.mediapipe_pose_full.json"
    if not (video.is_file() and labels.is_file()):
        print(f"\ntaiji: skipped ({video} or its pseudo-labels not found; set MOTIONPRIOR_DATA)")
        return
    frames, _ = read_video(video)
    ref = load_mediapipe_json(labels)
    starts = list(range(0, len(frames) - 10, window))
    sure, far, fps = [], {}, {}                                          # per window: (T_w, J)
    for s0 in starts:
        clip, pts, conf = frames[s0:s0 + window], ref.points[s0:s0 + window], ref.confidence[s0:s0 + window]
        init = complete_pose(pts[0])
        height = np.nanmax(pts[..., 1], 1) - np.nanmin(pts[..., 1], 1)
        sure.append((conf >= 0.8) & np.isfinite(pts).all(-1))
        for method, (p, rate) in every_method(clip, init, prior).items():
            fps.setdefault(method, []).append(rate)
            far.setdefault(method, []).append((np.linalg.norm(p - pts, axis=-1) > 0.1 * height[:, None]) & sure[-1])
    spans = ", ".join(f"{s0}-{s0 + len(w) - 1}" for s0, w in zip(starts, sure))
    print(f"\n| taiji (1280x720, frames {spans}) | far % per window | far % all | all minus full's, 95 % CI | frames/s |")
    print("|---|---|---|---|---|")
    every = np.concatenate(sure)
    draws = np.random.default_rng(0).integers(0, len(every), (2000, len(every)))   # frames, the same for all
    resampled = lambda f: 100 * f[draws].sum((1, 2)) / every[draws].sum((1, 2))
    full = resampled(np.concatenate(far["full"]))
    for method, fs in far.items():
        per = " / ".join(f"{100 * f.sum() / max(1, s.sum()):.1f}" for f, s in zip(fs, sure))
        total = 100 * np.concatenate(fs).sum() / every.sum()
        ci = "–" if method == "full" else "{:+.1f} to {:+.1f}".format(
            *np.percentile(resampled(np.concatenate(fs)) - full, [2.5, 97.5]))
        print(f"| {method} | {per} | {total:.1f} | {ci} | {np.mean(fps[method]):.1f} |", flush=True)


def run_speed(prior) -> None:
    print("\n| image | body height px | frames/s (full) | frames/s (no 3D feedback) | frames/s (with optical flow) |")
    print("|---|---|---|---|---|")
    m = generate_motion("walk", num_frames=30, rng=np.random.default_rng(5))
    warm = render_video(m.slice(0, 12), theta=1.2, image_size=(240, 320), body_height_px=180)
    track(warm.frames, warm.points2d[0], prior=prior)  # one-off costs: the prior's cached tensors, first calls
    for size, h in (((240, 320), 180), ((480, 640), 360)):
        vid = render_video(m, theta=1.2, image_size=size, body_height_px=h)
        full = track(vid.frames, vid.points2d[0], prior=prior)
        bare = track(vid.frames, vid.points2d[0])
        flow = track(vid.frames, vid.points2d[0], prior=prior, **METHODS["with_optical_flow"])
        fps = [r.num_frames / r.seconds for r in (full, bare, flow)]
        print(f"| {size[1]}x{size[0]} | {h} | " + " | ".join(f"{v:.1f}" for v in fps) + " |", flush=True)


def cmu_prior(root: Path) -> SnippetPrior | None:
    """A prior of the CMU motion capture under ``root`` (None when it is absent)."""
    from motionprior.datasets import load_cmu

    if not (root / "mocap" / "cmu").is_dir():
        return None
    motions = load_cmu(root)
    x = snippets_from_motions(motions, 11, 2, mirror=True)
    return SnippetPrior(PriorConfig()).fit(x)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--prior", default=None, help="SnippetPrior checkpoint for the 3D feedback")
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--skip", nargs="*", default=[], choices=["synthetic", "jhmdb", "speed", "sideways", "taiji"])
    args = ap.parse_args()
    if args.prior:
        prior = SnippetPrior.load(args.prior)
    else:
        # the default prior of `python train/fit_prior.py` (K = 32, rank 50) on the built-in motions
        motions = generate_dataset(num_subjects=12, motions_per_subject=8, num_frames=150, seed=0)
        x = snippets_from_motions(motions, 11, 2, mirror=True)
        prior = SnippetPrior(PriorConfig(), SnippetLayout()).fit(x)
    print(f"prior: {prior}")
    if "synthetic" not in args.skip:
        run_synthetic(prior, args.frames)
    root = Path(os.environ.get("MOTIONPRIOR_DATA", "../shared"))
    real = None
    if not {"jhmdb", "sideways", "taiji"} <= set(args.skip):
        real = prior if args.prior else cmu_prior(root)
        print(f"\nprior for the real video: {real}")
    if "jhmdb" not in args.skip:
        run_jhmdb(real, root)
    if "sideways" not in args.skip:
        run_sideways(real, root)
    if "taiji" not in args.skip:
        run_taiji(real, root)
    if "speed" not in args.skip:
        run_speed(prior)


if __name__ == "__main__":
    main()
