"""Track a video: ``python train/track.py video=PATH init=INIT.json [prior_checkpoint=PRIOR.pt] [detections=DET.json]``.

Writes ``track.npz``, ``track.json`` and ``overlay.mp4`` to ``out`` and logs to TensorBoard.
Without a video it renders a synthetic walk and starts from its true first-frame points.
"""

from __future__ import annotations

import sys
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from motionprior import SnippetPrior
from motionprior.errors import MotionPriorError
from motionprior.io.video import read_video, write_video
from motionprior.synth import generate_motion
from motionprior.synth.video import render_video
from motionprior.tracker import TrackerConfig, track
from motionprior.viz.overlay import draw_track

CONFIGS = str(Path(__file__).resolve().parent.parent / "configs")


def run_track(cfg: DictConfig):
    """Track, write the outputs, log to TensorBoard; returns the :class:`~motionprior.tracker.Track`."""
    options = TrackerConfig(**OmegaConf.to_container(cfg.tracker, resolve=True))
    truth = None
    if cfg.video is None:
        s = cfg.synthetic
        motion = generate_motion(s.kind, num_frames=int(s.frames), rng=np.random.default_rng(int(s.seed)))
        vid = render_video(motion, theta=np.deg2rad(float(s.yaw_deg)), image_size=tuple(s.image_size),
                           body_height_px=float(s.body_height_px), seed=int(s.seed))
        frames, fps, truth = vid.frames, vid.fps, vid.points2d
        init = cfg.init if cfg.init is not None else vid.points2d[0]
    else:
        if cfg.init is None:
            raise MotionPriorError("track.py needs init=INIT.json with a video (see python -m motionprior.tracker.make_init)")
        frames, fps = read_video(cfg.video)
        init = cfg.init
    prior = SnippetPrior.load(cfg.prior_checkpoint) if cfg.prior_checkpoint else None
    tr = track(frames, init, prior=prior, config=options, progress=bool(cfg.progress), fps=fps,
               detections=cfg.get("detections"))
    out = Path(cfg.out)
    paths = [tr.save(out / "track.npz"), tr.save(out / "track.json")]
    overlay = draw_track(frames, tr, None if truth is None else truth[tr.frames])
    paths.append(write_video(out / "overlay.mp4", overlay, fps))
    err = None if truth is None else np.linalg.norm(tr.points - truth[tr.frames], axis=-1)
    if cfg.logger.kind == "tensorboard":
        from torch.utils.tensorboard import SummaryWriter

        writer = SummaryWriter(log_dir=str(cfg.logger.log_dir))
        try:
            for i, f in enumerate(tr.frames):
                writer.add_scalar("track/confidence", float(tr.confidence[i].mean()), int(f))
                writer.add_scalar("track/residual", float(tr.part_residual[i].mean()), int(f))
                if err is not None:
                    writer.add_scalar("track/error_px", float(err[i].mean()), int(f))
            for i in np.linspace(0, len(overlay) - 1, min(4, len(overlay))).astype(int):
                writer.add_image("track/overlay", overlay[i], int(tr.frames[i]), dataformats="HWC")
            writer.add_scalar("track/frames_per_second", tr.num_frames / max(tr.seconds, 1e-9), 0)
        finally:
            writer.close()
    print(f"tracked {tr.num_frames} frames in {tr.seconds:.1f} s ({tr.num_frames / max(tr.seconds, 1e-9):.1f} frames/s)")
    if err is not None:
        print(f"2D error against the truth: mean {err.mean():.2f} px, within 10 px {100 * (err < 10).mean():.1f} %")
    for p in paths:
        print(f"wrote {p}")
    return tr


@hydra.main(version_base="1.3", config_path=CONFIGS, config_name="track")
def main(cfg: DictConfig) -> None:
    try:
        run_track(cfg)
    except MotionPriorError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
