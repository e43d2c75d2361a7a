"""The end-to-end demo: fit a prior, render a held-out motion, track it, reconstruct it.

Runs on built-in generated motions (no downloads, no shared data) or, with ``data="cmu"``,
on the CMU motion capture under ``$MOTIONPRIOR_DATA``. The frame-1 initialisation is the
held-out motion's true first-frame points, as a user would click them by hand.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .datasets import CMU_VAL_SUBJECTS, load_cmu, split_by_subject
from .errors import MotionPriorError
from .metrics import mpjpe, p_mpjpe, wa_mpjpe
from .motion import Motion
from .outputs import write_outputs
from .pipeline import VideoReconstruction, reconstruct_video
from .prior import PriorConfig, SnippetPrior
from .snippets import snippets_from_motions
from .synth import generate_dataset, generate_motion
from .io.video import write_video
from .synth.video import render_video
from .tracker.init import write_init


#: The demo's camera: a pinhole of this focal length (pixels, a 56-degree horizontal field of view
#: at 320 px) on a tripod a little above head height, pitched down by this much (radians).
DEMO_FOCAL, DEMO_PITCH = 300.0, 0.26


@dataclass
class DemoResult:
    """Attributes:
        mpjpe_mm, p_mpjpe_mm: 3D errors against the truth (camera frame), mm.
        wa_mpjpe_mm: the world-aligned error of the whole motion, trajectory included, mm.
        error2d_px: mean 2D tracking error, pixels.
        camera: the :class:`~motionprior.camera.FittedCamera` the reconstruction estimated;
            true_focal, true_pitch, true_height: the render's (pixels, radians, metres).
        seconds: total wall time.
        outputs: the files written, by name.
        result: the :class:`~motionprior.pipeline.VideoReconstruction`.
    """

    mpjpe_mm: float
    p_mpjpe_mm: float
    wa_mpjpe_mm: float
    error2d_px: float
    camera: object
    true_focal: float
    true_pitch: float
    true_height: float
    seconds: float
    outputs: dict[str, Path]
    result: VideoReconstruction

    def summary(self) -> str:
        """The errors, the camera, the time and the files, as printed by ``motionprior demo``."""
        c = self.camera
        lines = [f"errors against the truth: MPJPE {self.mpjpe_mm:.1f} mm, P-MPJPE {self.p_mpjpe_mm:.1f} mm, "
                 f"WA-MPJPE {self.wa_mpjpe_mm:.1f} mm, 2D {self.error2d_px:.2f} px; {self.seconds:.0f} s in all "
                 f"(tracking {self.result.seconds[0]:.0f} s, reconstruction {self.result.seconds[1]:.1f} s)",
                 f"camera estimated: focal {c.focal:.0f} px (true {self.true_focal:.0f}), pitch "
                 f"{np.degrees(c.pitch):.1f} deg (true {np.degrees(self.true_pitch):.1f}), roll "
                 f"{np.degrees(c.roll):.1f} deg (true 0.0), {c.height:.2f} m above the ground "
                 f"(true {self.true_height:.2f})"]
        lines += [f"  {name:<12} {p}" for name, p in self.outputs.items()]
        return "\n".join(lines)


def _motions(data: str, fps: float) -> tuple[list[Motion], Motion]:
    """Training motions and one held-out motion (a subject the prior does not see)."""
    if data == "synthetic":
        train = generate_dataset(num_subjects=10, motions_per_subject=6, num_frames=150, seed=0)
        test = generate_motion("walk", num_frames=150, rng=np.random.default_rng(2024))
        return train, test
    root = os.environ.get("MOTIONPRIOR_DATA")  # data == "cmu", checked by run_demo
    if not root:
        raise MotionPriorError("demo data=cmu reads $MOTIONPRIOR_DATA/mocap/cmu; set MOTIONPRIOR_DATA (e.g. ../shared)")
    split = split_by_subject(load_cmu(root, fps), CMU_VAL_SUBJECTS, 0.0)
    held = sorted(split.val, key=lambda m: m.name)
    return split.train, held[0]


def camera_yaw(motion: Motion, across_deg: float) -> float:
    """A yaw (radians) that films the motion's overall travel at ``across_deg`` from the line
    of sight, so a walker stays in the frame; ``across_deg`` itself for a motion that stays put."""
    d = motion.joints[-1, 0] - motion.joints[0, 0]
    if np.hypot(d[0], d[2]) < 0.3:
        return float(np.deg2rad(across_deg))
    # the image x axis is (cos yaw, sin yaw) in the world's (x, z): put the travel at across_deg from depth
    return float(np.arctan2(d[2], d[0]) + np.deg2rad(90.0 - across_deg))


def run_demo(out: str | os.PathLike = "out/demo", data: str = "synthetic", frames: int = 90,
             components: int = 16, yaw_deg: float = 70.0, progress: bool = True) -> DemoResult:
    """Run the whole system on a held-out motion and write every output to ``out``.

    A pinhole camera (:data:`DEMO_FOCAL`, pitched down by :data:`DEMO_PITCH`) films the motion's
    travel at ``yaw_deg`` from the line of sight (see :func:`camera_yaw`; mostly across the view, so that
    a walk stays in a perspective frame), at 320x240 with a
    140 px tall body; the reconstruction estimates the camera's focal length and tilt.

    Example:
        >>> from motionprior.demo import run_demo                        # doctest: +SKIP
        >>> r = run_demo("out/demo")                                     # doctest: +SKIP
        >>> round(r.p_mpjpe_mm)                                          # doctest: +SKIP
        60
    """
    if data not in ("synthetic", "cmu"):
        raise MotionPriorError(f"demo data must be 'synthetic' or 'cmu'; got {data!r}")
    t0 = time.perf_counter()
    say = print if progress else (lambda *a, **k: None)
    out = Path(out)
    fps = 30.0
    say(f"[1/5] motions ({data})", flush=True)
    train, test = _motions(data, fps)
    say(f"[2/5] fitting a prior on {len(train)} motions (K = {components})", flush=True)
    x = snippets_from_motions(train, 11, 2, mirror=True)
    prior = SnippetPrior(PriorConfig(num_components=components, rank=30)).fit(x)
    test = test.slice(0, frames)
    theta = camera_yaw(test, yaw_deg)
    say(f"[3/5] rendering {test.num_frames} frames of the held-out motion {test.name!r}", flush=True)
    vid = render_video(test, theta=theta, image_size=(240, 320), body_height_px=140, seed=1,
                       focal=DEMO_FOCAL, pitch=DEMO_PITCH)
    say("[4/5] tracking (with 3D feedback) and reconstructing", flush=True)
    res = reconstruct_video(vid.frames, vid.points2d[0], prior, progress=progress, fps=vid.fps)
    truth = torch.as_tensor(vid.camera_joints, dtype=torch.float64)
    pred = torch.as_tensor(res.joints3d, dtype=torch.float64)
    e3 = 1000 * float(mpjpe(pred, truth))
    p3 = 1000 * float(p_mpjpe(pred, truth))
    wa = 1000 * float(wa_mpjpe(pred, truth))
    e2 = float(np.linalg.norm(res.track.points - vid.points2d, axis=-1).mean())
    say("[5/5] writing outputs", flush=True)
    paths = {"prior": prior.save(out / "prior.pt"),
             "video": write_video(out / "video.mp4", vid.frames, vid.fps),
             "init": write_init(out / "init.json", vid.points2d[0], frame=0)}
    paths.update(write_outputs(out, res, vid.frames, fps=vid.fps))
    return DemoResult(e3, p3, wa, e2, res.reconstruction.camera, DEMO_FOCAL, DEMO_PITCH, float(vid.camera_height),
                      time.perf_counter() - t0, paths, res)
