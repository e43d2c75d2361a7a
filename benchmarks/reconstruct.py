"""Speed of reconstruct(): frames per second on a 300-frame sequence, and its scaling.

    python benchmarks/reconstruct.py [--prior out/prior.pt] [--frames 300]

Without ``--prior`` a prior (K = 32) is fitted on the built-in synthetic motions first. The
sequence is a held-out synthetic walk rendered at a random yaw; rows: clean 2D and 20 % of the
points missing in runs, then the scaling with T and with the number of components.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from motionprior import PriorConfig, SnippetLayout, SnippetPrior, reconstruct, snippets_from_motions
from motionprior.evaluation import render_case
from motionprior.metrics import p_mpjpe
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
    args = ap.parse_args()
    motions = generate_dataset(num_subjects=12, motions_per_subject=8, num_frames=150, seed=0)
    prior = SnippetPrior.load(args.prior) if args.prior else _prior(32, motions)
    rng = np.random.default_rng(7)
    walk = generate_motion("walk", rng=rng, num_frames=args.frames)
    print(f"prior: {prior}; threads: {torch.get_num_threads()}")
    print(f"{'case':<34}{'T':>6}{'K':>4}{'seconds':>9}{'frames/s':>10}{'P-MPJPE mm':>12}")
    for variant in ("a_clean", "c_missing20"):
        case = render_case(walk, variant, np.random.default_rng(1))
        sec, res = _time(case.points2d, prior)
        err = 1000 * float(p_mpjpe(res.joints3d.double(), case.truth))
        print(f"{variant:<34}{args.frames:>6}{prior.num_components:>4}{sec:>9.2f}{args.frames / sec:>10.1f}{err:>12.1f}", flush=True)
    case = render_case(walk, "a_clean", np.random.default_rng(1))
    for T in (50, 100, 200, args.frames):
        sec, _ = _time(case.points2d[:T], prior)
        print(f"{'scaling with T (clean)':<34}{T:>6}{prior.num_components:>4}{sec:>9.2f}{T / sec:>10.1f}{'':>12}", flush=True)
    for K in args.components:
        pk = _prior(K, motions)
        sec, res = _time(case.points2d, pk)
        err = 1000 * float(p_mpjpe(res.joints3d.double(), case.truth))
        print(f"{'scaling with K (clean, synthetic)':<34}{args.frames:>6}{K:>4}{sec:>9.2f}{args.frames / sec:>10.1f}{err:>12.1f}", flush=True)


if __name__ == "__main__":
    main()
