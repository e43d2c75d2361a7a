import torch

from motionprior.prior import kmeans, kmeans_plusplus


def _blobs(seed=0, k=4, n=200, d=6, spread=8.0):
    g = torch.Generator().manual_seed(seed)
    centers = torch.randn(k, d, generator=g) * spread
    labels = torch.arange(k).repeat_interleave(n)
    x = centers[labels] + torch.randn(k * n, d, generator=g)
    return x, labels, centers


def test_kmeans_recovers_planted_clusters():
    x, labels, centers = _blobs()
    res = kmeans(x, 4, generator=torch.Generator().manual_seed(1))
    # every planted cluster maps to exactly one found cluster
    for j in range(4):
        found = res.labels[labels == j]
        assert (found == found[0]).all()
    assert len(set(res.labels.tolist())) == 4
    err = torch.cdist(centers, res.centers).min(1).values
    assert err.max() < 0.3


def test_kmeans_plusplus_spreads_seeds():
    x, labels, _ = _blobs(seed=3)
    seeds = kmeans_plusplus(x, 4, torch.Generator().manual_seed(0))
    nearest = torch.cdist(seeds, x).argmin(1)
    assert len(set(labels[nearest].tolist())) == 4


def test_kmeans_restarts_keep_best_and_no_empty_cluster():
    x, _, _ = _blobs(seed=5, k=3)
    one = kmeans(x, 6, n_init=1, generator=torch.Generator().manual_seed(0))
    many = kmeans(x, 6, n_init=5, generator=torch.Generator().manual_seed(0))
    assert many.inertia <= one.inertia + 1e-6
    assert (torch.bincount(many.labels, minlength=6) > 0).all()


def test_kmeans_deterministic_for_a_generator():
    x, _, _ = _blobs(seed=7)
    a = kmeans(x, 4, generator=torch.Generator().manual_seed(2))
    b = kmeans(x, 4, generator=torch.Generator().manual_seed(2))
    assert torch.equal(a.labels, b.labels)
