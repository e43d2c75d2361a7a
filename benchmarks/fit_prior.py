"""Fit time and held-out log-likelihood of SnippetPrior against scikit-learn GaussianMixture.

    MOTIONPRIOR_DATA=../shared python benchmarks/fit_prior.py [--components 8 32 64] [--subset 5000]

Trains on CMU snippets (all of $MOTIONPRIOR_DATA/mocap/cmu at 30 fps, stride 1, mirrored), holds
out subjects 7 and 131, and prints one table. scikit-learn's full-covariance mixture is too slow
for all snippets in 660 dimensions, so every method is also run on the same random subset of the
training snippets; its size is printed. scikit-learn's full-covariance mixture is run with
``reg_covar`` equal to our variance floor (1e-6 m^2, also scikit-learn's default) and with 1e-4,
which suits it better in 660 dimensions; the speed-up is against the faster of the two.
"isotropic" rows are the paper's model exactly (no whitening; see motionprior/prior/mixture.py).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import torch

from motionprior.datasets import load_folder, split_by_subject
from motionprior.prior import PriorConfig, SnippetPrior
from motionprior.snippets import SnippetLayout, snippets_from_motions


def _ours(x_train, x_val, K, rank, floor, em_iters=0, whiten=True, points_per_direction=None):
    extra = {} if points_per_direction is None else {"points_per_direction": points_per_direction}
    cfg = PriorConfig(num_components=K, rank=rank, var_floor=floor, em_iters=em_iters, whiten=whiten, **extra)
    t0 = time.perf_counter()
    prior = SnippetPrior(cfg, SnippetLayout()).fit(x_train)
    sec = time.perf_counter() - t0
    return sec, prior.score(x_val) / x_val.shape[1]


def _sklearn(x_train, x_val, K, cov, floor, max_iter, seed):
    from sklearn.mixture import GaussianMixture

    gm = GaussianMixture(K, covariance_type=cov, reg_covar=floor, max_iter=max_iter, random_state=seed,
                         init_params="k-means++")
    t0 = time.perf_counter()
    gm.fit(x_train.double().numpy())
    sec = time.perf_counter() - t0
    return sec, float(gm.score(x_val.double().numpy())) / x_val.shape[1], gm.n_iter_


def _print_rows(rows, K) -> None:
    for name, n, sec, ll, speed in rows:
        sp = f"{speed:.1f}x" if speed is not None else ""
        print(f"{name:<42}{K:>4}{n:>9}{sec:>9.2f}{ll:>17.3f}{sp:>10}", flush=True)
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--components", type=int, nargs="+", default=[8, 32, 64])
    ap.add_argument("--subset", type=int, default=5000, help="training snippets for the subset rows")
    ap.add_argument("--rank", type=int, default=50)
    ap.add_argument("--var-floor", type=float, default=1e-6)
    ap.add_argument("--sklearn-max-iter", type=int, default=100)
    ap.add_argument("--sklearn-reg", type=float, nargs="+", default=[1e-6, 1e-4],
                    help="reg_covar values of the full-covariance rows")
    ap.add_argument("--em-iters", type=int, default=5, help="EM iterations of the 'ours+EM' rows")
    ap.add_argument("--skip-full-sklearn", action="store_true")
    ap.add_argument("--ours-only", action="store_true", help="only the SnippetPrior rows")
    args = ap.parse_args()
    root = os.environ.get("MOTIONPRIOR_DATA")
    if not root:
        raise SystemExit("set MOTIONPRIOR_DATA (e.g. MOTIONPRIOR_DATA=../shared)")
    torch.set_num_threads(os.cpu_count() or 1)
    t0 = time.perf_counter()
    # as configs/data/cmu.yaml: no 3-frame reference skeleton, and 01_01 once (as AMC)
    motions = load_folder(Path(root) / "mocap/cmu", exclude=["daz/standard.bvh", "original/fairmotion/01_01.bvh"],
                          progress=False)
    split = split_by_subject(motions, ["7", "131"])
    x_train = snippets_from_motions(split.train, 11, 1, mirror=True)
    x_val = snippets_from_motions(split.val, 11, 1, mirror=False)
    g = torch.Generator().manual_seed(0)
    sub = x_train[torch.randperm(x_train.shape[0], generator=g)[: args.subset]]
    print(f"data: {split.summary()}; loaded in {time.perf_counter() - t0:.1f} s")
    print(f"snippets: {x_train.shape[0]} train (mirrored), {x_val.shape[0]} held out, D={x_train.shape[1]}; "
          f"subset: {sub.shape[0]} random training snippets\n")
    header = f"{'method':<42}{'K':>4}{'train N':>9}{'fit s':>9}{'held-out LL/dim':>17}{'speed-up':>10}"
    print(header)
    print("-" * len(header))
    for K in args.components:
        rows = []
        s_full, ll_full = _ours(x_train, x_val, K, args.rank, args.var_floor)
        rows.append(("SnippetPrior k-means+SVD (all)", x_train.shape[0], s_full, ll_full, None))
        s_em, ll_em = _ours(x_train, x_val, K, args.rank, args.var_floor, args.em_iters)
        rows.append((f"SnippetPrior + {args.em_iters} EM iters (all)", x_train.shape[0], s_em, ll_em, None))
        s_sub, ll_sub = _ours(sub, x_val, K, args.rank, args.var_floor)
        rows.append(("SnippetPrior k-means+SVD (subset)", sub.shape[0], s_sub, ll_sub, None))
        s_iso, ll_iso = _ours(sub, x_val, K, args.rank, 1e-4, whiten=False, points_per_direction=0)
        rows.append(("paper, isotropic, floor 1e-4 (subset)", sub.shape[0], s_iso, ll_iso, None))
        if args.ours_only:
            _print_rows(rows, K)
            continue
        if not args.skip_full_sklearn:
            for reg in args.sklearn_reg:
                s, ll, it = _sklearn(sub, x_val, K, "full", reg, args.sklearn_max_iter, 0)
                rows.append((f"sklearn full reg {reg:g} ({it} it, subset)", sub.shape[0], s, ll, s / s_sub))
        s, ll, it = _sklearn(sub, x_val, K, "diag", args.var_floor, args.sklearn_max_iter, 0)
        rows.append((f"sklearn diag ({it} it, subset)", sub.shape[0], s, ll, s / s_sub))
        _print_rows(rows, K)
    print("speed-up = sklearn fit seconds / SnippetPrior fit seconds on the same subset")


if __name__ == "__main__":
    main()
