"""k-means with k-means++ seeding and restarts, vectorised in torch."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from ..errors import MotionPriorError


@dataclass(frozen=True)
class KMeansResult:
    """Result of :func:`kmeans`.

    Attributes:
        centers: ``(K, D)`` cluster centres.
        labels: ``(N,)`` int64 cluster of every point.
        inertia: sum of squared distances of points to their centres.
        iterations: Lloyd iterations of the best restart.
    """

    centers: torch.Tensor
    labels: torch.Tensor
    inertia: float
    iterations: int


def _sq_dist(x: torch.Tensor, x_sq: torch.Tensor, c: torch.Tensor, chunk: int = 16384) -> torch.Tensor:
    """``(N, K)`` squared distances, chunked over N so memory stays bounded."""
    c_sq = (c * c).sum(1)
    out = torch.empty(x.shape[0], c.shape[0], dtype=x.dtype, device=x.device)
    for s in range(0, x.shape[0], chunk):
        xs = x[s : s + chunk]
        out[s : s + chunk] = (x_sq[s : s + chunk, None] - 2.0 * xs @ c.T + c_sq[None]).clamp_min_(0)
    return out


def _nearest(x, x_sq, c, chunk: int = 16384) -> tuple[torch.Tensor, torch.Tensor]:
    d_min = torch.empty(x.shape[0], dtype=x.dtype, device=x.device)
    labels = torch.empty(x.shape[0], dtype=torch.long, device=x.device)
    c_sq = (c * c).sum(1)
    for s in range(0, x.shape[0], chunk):
        d = (x_sq[s : s + chunk, None] - 2.0 * x[s : s + chunk] @ c.T + c_sq[None]).clamp_min_(0)
        d_min[s : s + chunk], labels[s : s + chunk] = d.min(1)
    return d_min, labels


def kmeans_plusplus(x: torch.Tensor, k: int, generator: torch.Generator | None = None,
                    n_local_trials: int | None = None) -> torch.Tensor:
    """Greedy k-means++ seeding (Arthur & Vassilvitskii 2007).

    Args:
        x: ``(N, D)`` points.
        k: number of centres.
        generator: source of randomness (the global RNG is never touched when given).
        n_local_trials: candidates per step, best kept; default ``2 + log(k)``.

    Returns:
        ``(k, D)`` initial centres, rows of ``x``.
    """
    n = x.shape[0]
    trials = n_local_trials or 2 + int(torch.log(torch.tensor(float(k))).item())
    x_sq = (x * x).sum(1)
    first = torch.randint(n, (1,), generator=generator, device="cpu").item()
    centers = [x[first]]
    closest = (x_sq - 2.0 * x @ x[first] + x_sq[first]).clamp_min(0)
    for _ in range(1, k):
        total = closest.sum()
        if total <= 0:  # fewer distinct points than k: take any point
            idx = torch.randint(n, (trials,), generator=generator, device="cpu").to(x.device)
        else:
            idx = torch.multinomial((closest / total).cpu(), trials, replacement=True,
                                    generator=generator).to(x.device)
        cand = x[idx]
        d = (x_sq[None] - 2.0 * cand @ x.T + (cand * cand).sum(1)[:, None]).clamp_min(0)
        new_closest = torch.minimum(closest[None], d)
        best = int(new_closest.sum(1).argmin())
        centers.append(cand[best])
        closest = new_closest[best]
    return torch.stack(centers)


def kmeans(
    x: torch.Tensor,
    k: int,
    *,
    n_init: int = 3,
    max_iter: int = 100,
    tol: float = 1e-4,
    generator: torch.Generator | None = None,
) -> KMeansResult:
    """Lloyd's k-means with k-means++ seeding; the best of ``n_init`` restarts is returned.

    Args:
        x: ``(N, D)`` points, ``N >= k``.
        k: number of clusters.
        n_init: restarts with different seeds.
        max_iter: Lloyd iterations per restart.
        tol: stop when centres move less than ``tol`` times the mean per-dimension variance.
        generator: source of randomness.

    Returns:
        :class:`KMeansResult`. An empty cluster is re-seeded with the point farthest from its
        centre, so every cluster ends non-empty.

    Example:
        >>> import torch
        >>> g = torch.Generator().manual_seed(0)
        >>> x = torch.cat([torch.randn(50, 2, generator=g), torch.randn(50, 2, generator=g) + 10])
        >>> kmeans(x, 2, generator=g).labels.bincount().tolist()
        [50, 50]
    """
    if x.dim() != 2:
        raise MotionPriorError(f"kmeans expects points (N, D); got shape {tuple(x.shape)}")
    if not (1 <= k <= x.shape[0]):
        raise MotionPriorError(f"kmeans needs 1 <= k <= N; got k={k}, N={x.shape[0]}")
    x_sq = (x * x).sum(1)
    threshold = tol * float(x.var(0).mean()) if x.shape[0] > 1 else 0.0
    runs: list[KMeansResult] = []
    for _ in range(max(1, n_init)):
        centers = kmeans_plusplus(x, k, generator)
        it = 0
        for it in range(1, max_iter + 1):
            d_min, labels = _nearest(x, x_sq, centers)
            counts = torch.bincount(labels, minlength=k)
            sums = torch.zeros_like(centers).index_add_(0, labels, x)
            new = sums / counts.clamp_min(1)[:, None].to(x.dtype)
            empty = (counts == 0).nonzero().flatten()
            if empty.numel():
                far = d_min.topk(empty.numel()).indices
                new[empty] = x[far]
            shift = ((new - centers) ** 2).sum(1).max()
            centers = new
            if shift <= threshold and not empty.numel():
                break
        d_min, labels = _nearest(x, x_sq, centers)
        runs.append(KMeansResult(centers, labels, float(d_min.sum()), it))
    return min(runs, key=lambda r: r.inertia)
