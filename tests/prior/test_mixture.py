import math

import pytest
import torch

from motionprior import CheckpointError, MotionPriorError, PriorConfig, SnippetLayout, SnippetPrior
from motionprior.prior import weighted_pca

LAYOUT = SnippetLayout(length=1, fps=30.0, joint_names=tuple("abcdef"))  # D = 18


def planted(seed=0, n_per=(600, 400, 300), D=18, rank=3, spread=6.0):
    """A mixture of three low-rank-plus-isotropic Gaussians with known parameters."""
    g = torch.Generator().manual_seed(seed)
    xs, params = [], []
    for j, n in enumerate(n_per):
        mu = torch.randn(D, generator=g) * spread
        U, _ = torch.linalg.qr(torch.randn(D, rank, generator=g, dtype=torch.float64))
        lam = torch.tensor([4.0, 2.0, 1.0], dtype=torch.float64) * (j + 1)
        s2 = 0.01
        a = torch.randn(n, rank, generator=g, dtype=torch.float64) * lam.sqrt()
        e = torch.randn(n, D, generator=g, dtype=torch.float64) * math.sqrt(s2)
        e = e - (e @ U) @ U.T
        xs.append(mu.double() + a @ U.T + e)
        params.append((mu.double(), U, lam, s2))
    return torch.cat(xs).float(), params


def fitted(x, K=3, rank=3, whiten=False, **kw):
    cfg = PriorConfig(num_components=K, rank=rank, var_floor=1e-4, whiten=whiten, **kw)
    return SnippetPrior(cfg, LAYOUT).fit(x)


@pytest.mark.parametrize("whiten", [False, True])
def test_log_prob_matches_torch_distributions(whiten):
    x, _ = planted()
    prior = fitted(x, whiten=whiten)
    means = prior.mean_snippets()
    comps = [torch.distributions.MultivariateNormal(means[j], prior.covariance(j)) for j in range(3)]
    mix = torch.distributions.MixtureSameFamily(
        torch.distributions.Categorical(logits=prior.log_weights.double()),
        torch.distributions.MultivariateNormal(means, torch.stack([prior.covariance(j) for j in range(3)])),
    )
    xq = x[::37].double()
    torch.testing.assert_close(prior.log_prob(xq), mix.log_prob(xq), rtol=1e-9, atol=1e-8)
    torch.testing.assert_close(prior.component_log_prob(xq)[:, 1], comps[1].log_prob(xq), rtol=1e-9, atol=1e-8)


def test_fit_recovers_planted_mixture():
    x, params = planted()
    prior = fitted(x)
    assert sorted(prior.counts.long().tolist()) == [300, 400, 600]
    for mu, U, lam, s2 in params:
        j = int(torch.cdist(mu[None].float(), prior.means.float()).argmin())
        assert (prior.means[j].double() - mu).norm() < 0.3
        Uf = prior.bases[j].double()
        # the recovered subspace spans the planted one: principal angles near zero
        cosines = torch.linalg.svdvals(U.T @ Uf)
        assert cosines.min() > 0.98
        torch.testing.assert_close(prior.variances[j].double().sort(descending=True).values, lam, rtol=0.2, atol=0)
        assert abs(float(prior.noise_var[j]) - s2) / s2 < 0.2
    torch.testing.assert_close(prior.weights.sum(), torch.tensor(1.0, dtype=torch.float64))


def test_whitening_helps_when_the_residual_shape_is_shared():
    """Low-rank clusters whose leftover variance has one shared, very uneven shape (as in mocap,
    where some coordinates barely move): the whitened model should score held-out data higher."""
    g = torch.Generator().manual_seed(4)
    D, n = 30, 3000
    scales = torch.logspace(-3, 0, D, dtype=torch.float64)  # shared residual std per coordinate
    def draw(n):
        xs = []
        for j in range(3):
            gj = torch.Generator().manual_seed(100 + j)
            mu = torch.randn(D, generator=gj, dtype=torch.float64) * scales * 3
            U, _ = torch.linalg.qr(torch.randn(D, 2, generator=gj, dtype=torch.float64))
            a = torch.randn(n, 2, generator=g, dtype=torch.float64) * 0.5
            xs.append(mu + a @ U.T + torch.randn(n, D, generator=g, dtype=torch.float64) * scales)
        return torch.cat(xs)
    train, test = draw(n), draw(n)
    layout = SnippetLayout(length=1, fps=30.0, joint_names=tuple("abcdefghij"))
    scores = {}
    for whiten in (False, True):
        cfg = PriorConfig(num_components=3, rank=2, var_floor=1e-8, whiten=whiten)
        scores[whiten] = SnippetPrior(cfg, layout).fit(train.float()).score(test)
    assert scores[True] > scores[False] + 20.0, scores  # nats per sample


def test_density_integrates_to_one_in_low_dimension():
    g = torch.Generator().manual_seed(0)
    x = torch.cat([torch.randn(500, 3, generator=g) * 0.5, torch.randn(500, 3, generator=g) * 0.3 + 3])
    prior = SnippetPrior(PriorConfig(num_components=2, rank=1, var_floor=1e-3),
                         SnippetLayout(1, 30.0, ("p",))).fit(x)
    # Monte Carlo: E_q[p/q] = 1 with q a broad Gaussian
    q = torch.distributions.MultivariateNormal(torch.full((3,), 1.5, dtype=torch.float64), torch.eye(3, dtype=torch.float64) * 4)
    s = 1.5 + 2.0 * torch.randn(200000, 3, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    ratio = (prior.log_prob(s) - q.log_prob(s)).exp().mean()
    assert abs(float(ratio) - 1.0) < 0.02


def test_small_cluster_below_rank_is_proper():
    x, _ = planted(n_per=(600, 400, 4), spread=20.0)
    prior = fitted(x, rank=6, whiten=False)
    small = int(prior.counts.argmin())
    assert int(prior.counts[small]) == 4
    # 3 real directions, the rest padded at the floor variance
    C = prior.covariance(small)
    evals = torch.linalg.eigvalsh(C)
    assert evals.min() >= 1e-4 * 0.999
    assert torch.isfinite(prior.log_prob(x)).all()


def test_responsibilities_predict_and_sample():
    x, _ = planted()
    prior = fitted(x)
    r = prior.responsibilities(x[:50])
    torch.testing.assert_close(r.sum(1), torch.ones(50))
    assert torch.equal(r.argmax(1), prior.predict(x[:50]))
    s, comp = prior.sample(3000, generator=torch.Generator().manual_seed(0))
    assert s.shape == (3000, 18)
    freq = torch.bincount(comp, minlength=3).float() / 3000
    torch.testing.assert_close(freq, prior.weights.float(), atol=0.03, rtol=0)
    # samples are predicted as their own component and score like the training data
    assert (prior.predict(s) == comp).float().mean() > 0.98
    assert abs(prior.score(s) - prior.score(x)) < 1.0


@pytest.mark.parametrize("whiten", [False, True])
def test_em_refinement_does_not_lower_training_likelihood(whiten):
    x, _ = planted(seed=2)
    prior = fitted(x, K=3, em_iters=4, whiten=whiten)
    ll = prior.fit_report_.em_log_likelihood
    assert len(ll) == 5
    assert all(b >= a - 1e-6 for a, b in zip(ll, ll[1:]))


def test_save_load_roundtrip_strict(tmp_path):
    x, _ = planted()
    prior = fitted(x, whiten=True)
    path = prior.save(tmp_path / "p.pt", meta={"data": "planted"})
    loaded = SnippetPrior.load(path)
    torch.testing.assert_close(loaded.log_prob(x[:20]), prior.log_prob(x[:20]))
    assert loaded.config == prior.config and loaded.layout == prior.layout
    assert loaded.meta == {"data": "planted"}
    assert not list(tmp_path.glob("*.tmp"))


def test_load_rejects_corrupt_and_mismatched(tmp_path):
    x, _ = planted()
    prior = fitted(x)
    bad = tmp_path / "corrupt.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="corrupt.pt"):
        SnippetPrior.load(bad)
    ckpt = prior.checkpoint()
    ckpt["version"] = 99
    torch.save(ckpt, tmp_path / "v.pt")
    with pytest.raises(CheckpointError, match="version 99"):
        SnippetPrior.load(tmp_path / "v.pt")
    ckpt = prior.checkpoint()
    ckpt["config"]["rank"] = 5
    torch.save(ckpt, tmp_path / "m.pt")
    with pytest.raises(CheckpointError, match="does not match"):
        SnippetPrior.load(tmp_path / "m.pt")
    with pytest.raises(CheckpointError, match="no such"):
        SnippetPrior.load(tmp_path / "missing.pt")


def test_bad_input_shapes_raise_clear_errors():
    x, _ = planted()
    prior = fitted(x)
    with pytest.raises(MotionPriorError, match=r"\(B, 18\)"):
        prior.log_prob(torch.zeros(4, 17))
    with pytest.raises(MotionPriorError, match="N >= K"):
        SnippetPrior(PriorConfig(num_components=5, rank=2), LAYOUT).fit(x[:3])
    with pytest.raises(MotionPriorError, match="var_floor"):
        PriorConfig(var_floor=0.0)


def test_weighted_pca_matches_unweighted_duplication():
    g = torch.Generator().manual_seed(0)
    x = torch.randn(40, 6, generator=g, dtype=torch.float64)
    w = torch.randint(1, 4, (40,), generator=g).double()
    dup = x.repeat_interleave(w.long(), dim=0)
    a = weighted_pca(x, w, 3, 1e-6)
    b = weighted_pca(dup, None, 3, 1e-6)
    torch.testing.assert_close(a[0], b[0])
    torch.testing.assert_close(a[2], b[2])
    torch.testing.assert_close(a[3], b[3])


def test_module_to_dtype_and_state_dict_buffers():
    x, _ = planted()
    prior = fitted(x)
    names = set(prior.state_dict())
    assert {"means", "bases", "variances", "noise_var", "log_weights", "var_floor", "counts"} <= names
    assert list(prior.parameters()) == []
    assert prior.means.dtype == torch.float64
    f = prior.float()
    assert f.means.dtype == torch.float32 and torch.isfinite(f.log_prob(x[:5])).all()


def test_rank_cap_protects_small_clusters_from_overfitting():
    """With few members per cluster, minor directions are noise: capping the rank at
    n_j / points_per_direction scores held-out data higher than always keeping ``rank``."""
    g = torch.Generator().manual_seed(8)
    D = 30
    U, _ = torch.linalg.qr(torch.randn(D, 2, generator=g, dtype=torch.float64))

    def draw(n):
        return (torch.randn(n, 2, generator=g, dtype=torch.float64) * 2.0) @ U.T + \
            0.1 * torch.randn(n, D, generator=g, dtype=torch.float64)

    train, test = draw(120), draw(2000)
    layout = SnippetLayout(length=1, fps=30.0, joint_names=tuple("abcdefghij"))
    score = {}
    for ppd in (0.0, 20.0):
        cfg = PriorConfig(num_components=1, rank=25, var_floor=1e-6, whiten=False, points_per_direction=ppd)
        prior = SnippetPrior(cfg, layout).fit(train.float())
        score[ppd] = prior.score(test)
        assert prior.fit_report_.singular_values[0].gt(0).sum() == (25 if ppd == 0 else 6)
    assert score[20.0] > score[0.0] + 1.0, score  # measured: 19.7 against 17.4 nats
