"""Fitting the snippet prior: k-means, a truncated SVD per cluster, optional mixture-of-PPCA EM."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import torch

from ..errors import MotionPriorError
from .kmeans import kmeans

Progress = Callable[[str, int, int], None]


@dataclass
class FitReport:
    """What a fit did.

    Attributes:
        cluster_sizes: ``(K,)`` snippets per k-means cluster.
        singular_values: ``(K, r)`` kept singular values per cluster (zeros where padded).
        inertia: k-means objective of the chosen restart.
        kmeans_iterations: Lloyd iterations of that restart.
        em_log_likelihood: mean training log-likelihood per snippet after k-means/SVD and after
            each EM iteration (nats).
        em_val_log_likelihood: the same on the held-out snippets passed as ``x_val``.
        seconds: wall time per stage.
    """

    cluster_sizes: list[int]
    singular_values: torch.Tensor
    inertia: float
    kmeans_iterations: int
    em_log_likelihood: list[float] = field(default_factory=list)
    em_val_log_likelihood: list[float] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)


def weighted_pca(x: torch.Tensor, weights: torch.Tensor | None, rank: int, var_floor: float,
                 points_per_direction: float = 0.0):
    """Mean and top-``rank`` principal directions of weighted points, in float64.

    Args:
        x: ``(n, D)`` points.
        weights: ``(n,)`` non-negative weights, or ``None`` for all ones.
        rank: directions to keep; fewer exist when ``n - 1 < rank`` (the rest are zero-padded).
        var_floor: smallest variance returned.
        points_per_direction: keep at most ``n_eff / points_per_direction`` directions (0 = no
            cap), since a small cluster's minor directions are noise that held-out data pays for.

    Returns:
        ``(mean (D,), basis (D, rank), variances (rank,), noise_var (), singular_values (rank,))``
        with ``variances = S^2 / n_eff`` and ``noise_var`` the mean discarded variance.
    """
    x = x.to(torch.float64)
    n, D = x.shape
    w = torch.ones(n, dtype=torch.float64, device=x.device) if weights is None else weights.to(torch.float64)
    total = w.sum()
    mean = (w[:, None] * x).sum(0) / total
    xc = (x - mean) * w.sqrt()[:, None]
    if n > D:  # eigh of the scatter is the SVD of xc, at n D^2 instead of 2 n D^2
        evals, evecs = torch.linalg.eigh(xc.T @ xc)
        sv2, vecs = evals.flip(0).clamp_min(0), evecs.flip(1)
    else:
        _, s, vh = torch.linalg.svd(xc, full_matrices=False)
        sv2, vecs = s * s, vh.T
    var_all = sv2 / total
    k = min(rank, max(int(n) - 1, 0), D)
    if points_per_direction > 0:
        k = min(k, int(float(total) / points_per_direction))
    trace = float(var_all.sum())
    kept = var_all[:k]
    noise = max((trace - float(kept.sum())) / max(D - k, 1), var_floor)
    basis = torch.zeros(D, rank, dtype=torch.float64, device=x.device)
    variances = torch.full((rank,), noise, dtype=torch.float64, device=x.device)
    svals = torch.zeros(rank, dtype=torch.float64, device=x.device)
    basis[:, :k] = vecs[:, :k]
    variances[:k] = kept.clamp_min(var_floor)
    svals[:k] = sv2[:k].sqrt()
    return mean, basis, variances, torch.tensor(noise, dtype=torch.float64), svals


def whitening(x: torch.Tensor, var_floor: float) -> tuple[torch.Tensor, torch.Tensor]:
    """``(W, W^-1)``, both ``(D, D)`` float64: ``W = G^(-1/2)`` for the covariance ``G`` of
    ``x`` ``(N, D)``, its eigenvalues floored at ``var_floor``.

    The global covariance, not the pooled within-cluster one: on CMU snippets it gives the higher
    held-out likelihood (3.67 against 3.00 nats per dimension at K = 32).
    """
    x = x.to(torch.float64)
    xc = x - x.mean(0)
    evals, evecs = torch.linalg.eigh(xc.T @ xc / max(x.shape[0] - 1, 1))
    evals = evals.clamp_min(var_floor)
    return (evecs * evals.rsqrt()) @ evecs.T, (evecs * evals.sqrt()) @ evecs.T


#: Floor of the component variances in whitened coordinates, where 1 is the data's own variance.
WHITENED_VAR_FLOOR = 1e-6


def _params_from_labels(x, labels, K, rank, var_floor, points_per_direction=0.0):
    D = x.shape[1]
    means = torch.zeros(K, D, dtype=torch.float64)
    bases = torch.zeros(K, D, rank, dtype=torch.float64)
    variances = torch.zeros(K, rank, dtype=torch.float64)
    noise = torch.zeros(K, dtype=torch.float64)
    svals = torch.zeros(K, rank, dtype=torch.float64)
    counts = torch.bincount(labels, minlength=K)
    for j in range(K):
        members = x[labels == j]
        means[j], bases[j], variances[j], noise[j], svals[j] = weighted_pca(
            members, None, rank, var_floor, points_per_direction)
    log_weights = (counts.double() / counts.sum()).log()
    return dict(means=means, bases=bases, variances=variances, noise_var=noise,
                log_weights=log_weights, counts=counts.double()), svals


def fit_mixture(x: torch.Tensor, config, progress: Progress | None = None,
                x_val: torch.Tensor | None = None):
    """Fit the mixture's statistics to ``x`` ``(N, D)``; returns ``(params, FitReport)``.

    The paper's recipe: k-means into ``K`` clusters, then per cluster a truncated SVD of the
    centred members (``Lambda_j = U S^2 U^T / n_j``) and ``pi_j = n_j / N``. With
    ``config.em_iters > 0``, exact EM for the mixture of probabilistic PCAs follows (Tipping &
    Bishop 1999), starting from that solution; responsibilities under ``config.em_prune`` are
    dropped in the M-step. ``x_val`` ``(M, D)``, when given, is scored after every EM iteration.
    """
    x = torch.as_tensor(x)
    if x.dim() != 2 or not x.is_floating_point():
        raise MotionPriorError(f"fit expects float snippets (N, D); got {tuple(x.shape)} {x.dtype}")
    K, rank = config.num_components, min(config.rank, x.shape[1])
    if x.shape[0] < K:
        raise MotionPriorError(f"cannot fit {K} components to {x.shape[0]} snippets; need N >= K")
    if not torch.isfinite(x).all():
        raise MotionPriorError("training snippets hold NaN or inf")
    gen = torch.Generator().manual_seed(int(config.seed))
    report_seconds = {}
    t0 = time.perf_counter()
    if progress:
        progress("kmeans", 0, 1)
    km = kmeans(x.to(torch.float32), K, n_init=config.kmeans_restarts, max_iter=config.kmeans_iters,
                generator=gen)
    report_seconds["kmeans"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    if config.whiten:
        W, W_inv = whitening(x, config.var_floor)
        floor = WHITENED_VAR_FLOOR
        xw = x.to(torch.float64) @ W.T
        x_val = None if x_val is None else x_val.to(torch.float64)
    else:
        W = W_inv = torch.eye(x.shape[1], dtype=torch.float64)
        floor = config.var_floor
        xw = x
    params, svals = _params_from_labels(xw, km.labels, K, rank, floor, config.points_per_direction)
    params.update(whitener=W, unwhitener=W_inv, var_floor=floor)
    report_seconds["svd"] = time.perf_counter() - t0
    report = FitReport(cluster_sizes=params["counts"].long().tolist(), singular_values=svals.float(),
                       inertia=km.inertia, kmeans_iterations=km.iterations, seconds=report_seconds)
    if config.em_iters:
        t0 = time.perf_counter()
        D = x.shape[1]
        work = _generic_prior(config, D).double()
        work.set_parameters(**params)
        for it in range(config.em_iters):
            if progress:
                progress("em", it, config.em_iters)
            joint = work.joint_log_prob(x.to(torch.float64))
            report.em_log_likelihood.append(float(torch.logsumexp(joint, 1).mean()))
            if x_val is not None and len(x_val):
                report.em_val_log_likelihood.append(work.score(x_val.to(torch.float64)))
            resp = torch.softmax(joint, 1)
            params.update(_m_step(xw, resp, rank, floor, config.em_prune, config.points_per_direction))
            work.set_parameters(**params)
        report.em_log_likelihood.append(work.score(x.to(torch.float64)))
        if x_val is not None and len(x_val):
            report.em_val_log_likelihood.append(work.score(x_val.to(torch.float64)))
        report_seconds["em"] = time.perf_counter() - t0
    return params, report


def _generic_prior(config, D):
    """A prior of dimension ``D`` to evaluate densities with during EM."""
    from .mixture import SnippetPrior
    from ..snippets import SnippetLayout

    if D % 3:
        raise MotionPriorError(f"snippet dimension {D} is not a multiple of 3")
    return SnippetPrior(config, SnippetLayout(length=1, fps=1.0, joint_names=tuple(str(i) for i in range(D // 3))))


def _m_step(x, resp, rank, var_floor, prune, points_per_direction=0.0):
    K = resp.shape[1]
    D = x.shape[1]
    means = torch.zeros(K, D, dtype=torch.float64)
    bases = torch.zeros(K, D, rank, dtype=torch.float64)
    variances = torch.zeros(K, rank, dtype=torch.float64)
    noise = torch.zeros(K, dtype=torch.float64)
    nk = resp.sum(0)
    for j in range(K):
        keep = resp[:, j] > prune
        if int(keep.sum()) == 0:  # a component that lost all mass keeps a tiny weight at its mean
            keep = resp[:, j] >= resp[:, j].max()
        means[j], bases[j], variances[j], noise[j], _ = weighted_pca(
            x[keep], resp[keep, j], rank, var_floor, points_per_direction)
    nk = nk.clamp_min(1e-12)
    return dict(means=means, bases=bases, variances=variances, noise_var=noise,
                log_weights=(nk / nk.sum()).log(), counts=nk)
