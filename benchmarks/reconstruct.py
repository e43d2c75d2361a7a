"""Speed of reconstruct(): frames per second on a 300-frame sequence, and its scaling.

    python benchmarks/reconstruct.py [--prior out/prior.pt] [--frames 300] [--out FILE.md]

The pinhole rows come first: 60-, 90- and 120-frame clips of a held-out walk filmed by cameras of
the real-camera protocol (:mod:`motionprior.evaluation.real_camera`, with the detector's
errors), lifted with the camera known and with its focal length and tilt estimated (the
default of ``lift_keypoints``), medians of several clips.

Without ``--prior`` a prior (K = 32) is fitted on the built-in synthetic motions first. The
sequence is a held-out synthetic walk rendered at a random yaw; rows: clean 2D and 20 % of the
points missing in runs (default settings, then the ``fast`` preset, ``ReconstructConfig.fast()``,
then the default on one thread, ``workers=1``), then
the seconds per stage of one call (clean and missing), then the scaling with T and with the number
of components, then the per-snippet solver against the autograd-only MAP (``--autograd-steps``) on one objective: eq. (2)
(robust log-likelihood plus the mixture's log-density) at each window's best snippet, summed.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numpy as np
import torch

from motionprior import PriorConfig, SnippetLayout, SnippetPrior, reconstruct, snippets_from_motions
from motionprior.evaluation import render_case
from motionprior.metrics import p_mpjpe
from motionprior.reconstruct import ReconstructConfig
from motionprior.reconstruct.api import cut_windows
from motionprior.reconstruct.posterior import prior_tensors
from motionprior.reconstruct.robust import body_size
from motionprior.reconstruct.solver import objective, solve_snippets
from motionprior.synth import generate_dataset, generate_motion


def _prior(K: int, motions) -> SnippetPrior:
    x = snippets_from_motions(motions, 11, 1, mirror=True)
    return SnippetPrior(PriorConfig(num_components=K, rank=50), SnippetLayout()).fit(x)


def _time(points, prior, repeats: int = 2, **options):
    best, res = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = reconstruct(points, prior, **options)
        best = min(best, time.perf_counter() - t0)
    return best, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--prior", default=None, help="a SnippetPrior checkpoint (default: fit one on synthetic data)")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--components", type=int, nargs="+", default=[8, 16, 32, 64])
    ap.add_argument("--autograd-steps", type=int, nargs="+", default=[100, 300, 1000])
    ap.add_argument("--out", default=None, help="also write the pinhole table (markdown) to this file")
    ap.add_argument("--clips", type=int, default=5, help="clips per pinhole row")
    args = ap.parse_args()
    motions = generate_dataset(num_subjects=12, motions_per_subject=8, num_frames=150, seed=0)
    prior = SnippetPrior.load(args.prior) if args.prior else _prior(32, motions)
    rng = np.random.default_rng(7)
    walk = generate_motion("walk", rng=rng, num_frames=args.frames)
    print(f"prior: {prior}; threads: {torch.get_num_threads()}")
    lines = pinhole_rows(prior, motions, args.clips)
    if args.out:
        from motionprior.atomic import atomic_write

        atomic_write(args.out, lambda tmp: open(tmp, "w").write("\n".join(lines) + "\n"))
        print(f"wrote {args.out}")
    print(f"{'case':<34}{'T':>6}{'K':>4}{'seconds':>9}{'frames/s':>10}{'P-MPJPE mm':>12}")
    presets = (("", ReconstructConfig()), (", fast", ReconstructConfig.fast()),
               (", workers=1", ReconstructConfig(workers=1)))
    for preset, config in presets:
        for variant in ("a_clean", "c_missing20"):
            case = render_case(walk, variant, np.random.default_rng(1))
            sec, res = _time(case.points2d, prior, config=config)
            err = 1000 * float(p_mpjpe(res.joints3d.double(), case.truth))
            name = variant + preset
            print(f"{name:<34}{args.frames:>6}{prior.num_components:>4}{sec:>9.2f}{args.frames / sec:>10.1f}{err:>12.1f}", flush=True)
    for variant in ("a_clean", "c_missing20"):
        stage_breakdown(render_case(walk, variant, np.random.default_rng(1)).points2d, prior, variant)
    print()
    case = render_case(walk, "a_clean", np.random.default_rng(1))
    for T in (50, 100, 200, args.frames):
        sec, _ = _time(case.points2d[:T], prior)
        print(f"{'scaling with T (clean)':<34}{T:>6}{prior.num_components:>4}{sec:>9.2f}{T / sec:>10.1f}{'':>12}", flush=True)
    for K in args.components:
        pk = _prior(K, motions)
        sec, res = _time(case.points2d, pk)
        err = 1000 * float(p_mpjpe(res.joints3d.double(), case.truth))
        print(f"{'scaling with K (clean, synthetic)':<34}{args.frames:>6}{K:>4}{sec:>9.2f}{args.frames / sec:>10.1f}{err:>12.1f}", flush=True)
    compare_autograd(prior, case.points2d[: min(args.frames, 100)], args.autograd_steps)


#: Stages of ``reconstruct`` for the breakdown: (label, file, function).
STAGES = (
    ("fast E-steps (moment_posteriors)", "solver.py", "_moments"),
    ("exact E-steps (camera update + final)", "solver.py", "_exact"),
    ("camera updates (refine_yaw)", "camera_fit.py", "refine_yaw"),
    ("point variances of the chosen path", "exact.py", "chosen_point_variance"),
    ("image detail", "image_detail.py", "restore_image_detail"),
    ("ground contact and foot locking", "api.py", "ground_contact"),
)


def pinhole_rows(prior, motions, clips: int = 5) -> list[str]:
    """Frames per second with a pinhole camera, known and estimated (module docstring); prints
    and returns the markdown table."""
    import math

    from motionprior import PinholeCamera
    from motionprior.evaluation.real_camera import render_camera_case

    walk = generate_motion("walk", rng=np.random.default_rng(21), num_frames=120)
    lines = ["| pinhole camera | T | frames/s (median of clips) | P-MPJPE mm | pitch error ° | focal error % |",
             "|---|---|---|---|---|---|"]
    print("\npinhole camera, clips of a held-out walk (real-camera protocol, detector errors)")
    for T in (60, 90, 120):
        for known in (True, False):
            fps, errs, dp, df = [], [], [], []
            for k in range(clips):
                case = render_camera_case(walk.slice(0, T), "p_detector", np.random.default_rng(100 + k))
                c = case.camera
                cam = (PinholeCamera(c.image_size, focal=c.focal, pitch=c.pitch, roll=c.roll) if known
                       else PinholeCamera(c.image_size))
                sec, res = _time(case.points2d, prior, camera=cam)
                fps.append(T / sec)
                errs.append(1000 * float(p_mpjpe(res.joints3d.double(), case.truth)))
                dp.append(abs(math.degrees(res.camera.pitch - c.pitch)))
                df.append(100 * abs(res.camera.focal / c.focal - 1))
            name = "known" if known else "estimated focal and tilt"
            line = (f"| {name} | {T} | {np.median(fps):.0f} | {np.mean(errs):.1f} | "
                    f"{np.median(dp):.1f} | {np.median(df):.0f} |")
            lines.append(line)
            print(line, flush=True)
    return lines


def stage_breakdown(points, prior, label: str) -> None:
    """Seconds per stage of one ``reconstruct`` call on one thread (``workers=1``: cProfile sees
    only its own thread), from cProfile (which adds a few per cent)."""
    one = ReconstructConfig(workers=1)
    reconstruct(points, prior, config=one)  # warm the cached prior tensors
    prof = cProfile.Profile()
    prof.enable()
    reconstruct(points, prior, config=one)
    prof.disable()
    stats = pstats.Stats(prof).stats
    cum = lambda file, fn: sum(v[3] for k, v in stats.items() if k[0].endswith(file) and k[2] == fn)
    total = cum("api.py", "reconstruct")
    print(f"\nstages of one call on one thread, {label} ({points.shape[0]} frames, under cProfile: {total:.2f} s)")
    rest = total
    for name, file, fn in STAGES:
        sec = cum(file, fn)
        rest -= sec
        print(f"  {name:<44}{sec:>7.2f} s{100 * sec / total:>6.0f} %")
    print(f"  {'everything else':<44}{rest:>7.2f} s{100 * rest / total:>6.0f} %", flush=True)


def _objective_of(prior, y, mask, cfg):
    """Solve every window; eq. (2) at each window's best hypothesis, summed, and the seconds."""
    pt, mom, st = prior_tensors(prior, cfg.exact_dim)
    t0 = time.perf_counter()
    hyp = solve_snippets(prior, pt, y, mask, cfg, mom=mom, st=st)
    sec = time.perf_counter() - t0
    ar = torch.arange(y.shape[0])
    best = hyp.objective.argmax(1)
    out_std = cfg.outlier_sigma * body_size(y.double(), mask)
    with torch.no_grad():
        obj = objective(prior, hyp.snippet[ar, best], y.double(), mask, hyp.theta[ar, best], hyp.scale[ar, best],
                        hyp.offset[ar, best], cfg, out_std)
    return float(obj.sum()), sec


def compare_autograd(prior, points, steps_list) -> None:
    """The EM solver against autograd-only MAP on the same windows and the same objective."""
    _, y, mask = cut_windows(points, torch.isfinite(points).all(-1), 11, ReconstructConfig().stride)
    print(f"\nper-snippet MAP on {y.shape[0]} windows: eq. (2) summed over windows (higher is better)")
    print(f"{'solver':<34}{'seconds':>9}{'objective':>14}")
    ours, sec = _objective_of(prior, y, mask, ReconstructConfig())
    print(f"{'EM + exact E-step (default)':<34}{sec:>9.2f}{ours:>14.1f}", flush=True)
    for steps in steps_list:
        cfg = ReconstructConfig(closed_form=False, refine_steps=steps)
        obj, sec_a = _objective_of(prior, y, mask, cfg)
        print(f"{f'autograd-only, {steps} Adam steps':<34}{sec_a:>9.2f}{obj:>14.1f}"
              f"   ({sec_a / sec:.1f}x the time; ours {'higher' if ours >= obj else 'lower'})", flush=True)


if __name__ == "__main__":
    main()
