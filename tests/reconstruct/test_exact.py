"""The exact (dense-covariance) component posterior against plain Gaussian conditioning."""

import math

import pytest
import torch

from motionprior import PriorConfig, SnippetLayout, SnippetPrior, snippets_from_motions
from motionprior.camera import project, projection_matrix
from motionprior.reconstruct.exact import (SubspaceTensors, chosen_point_variance, component_posteriors,
                                          exact_point_variance, exact_posteriors, image_terms, subspace_snippets)
from motionprior.reconstruct.posterior import PriorTensors
from motionprior.synth import generate_dataset

F64 = torch.float64


@pytest.fixture(scope="module")
def prior_and_snippets():
    motions = generate_dataset(num_subjects=4, motions_per_subject=4, num_frames=60, seed=3)
    x = snippets_from_motions(motions, 11, 2, mirror=True)
    prior = SnippetPrior(PriorConfig(num_components=3, rank=10, kmeans_restarts=1), SnippetLayout()).fit(x)
    return prior, x


def _dense(prior, j, y, w, theta, s, v, sigma, pitch, roll):
    """Condition N(mu_j, S_j) on the observed coordinates, the textbook way."""
    D = prior.dim
    S = prior.covariance(j)
    mu = prior.mean_snippets()[j].double()
    H = torch.block_diag(*[projection_matrix(theta, s, pitch, roll)] * (D // 3))   # (2P, D)
    keep = (w > 0).repeat_interleave(2)
    Ho, yo = H[keep], (y - v).reshape(-1)[keep]
    noise = (sigma ** 2 / w[w > 0]).repeat_interleave(2)
    C = Ho @ S @ Ho.T + torch.diag(noise)
    r = yo - Ho @ mu
    sol = torch.linalg.solve(C, r)
    mean = mu + S @ Ho.T @ sol
    cov = S - S @ Ho.T @ torch.linalg.solve(C, Ho @ S)
    log_ev = -0.5 * (r @ sol + torch.logdet(C) + len(r) * math.log(2 * math.pi))
    return mean.reshape(-1, 3), log_ev, torch.diagonal(cov).reshape(-1, 3).mean(-1)


@pytest.mark.parametrize("pitch,roll", [(0.0, 0.0), (0.2, 0.05)])
def test_exact_posterior_equals_dense_gaussian_conditioning(prior_and_snippets, pitch, roll):
    prior, x = prior_and_snippets
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, dim=prior.dim)  # all directions: exactly the dense model
    g = torch.Generator().manual_seed(0)
    X = x[[4, 40]].double().reshape(2, -1, 3)
    theta = torch.tensor([0.3, 2.5], dtype=F64)
    s = torch.tensor([150.0, 90.0], dtype=F64)
    v = torch.tensor([[300.0, 200.0], [250.0, 260.0]], dtype=F64)
    y = project(X, theta, s, v, pitch, roll) + torch.randn(2, X.shape[1], 2, generator=g, dtype=F64)
    w = torch.rand(2, X.shape[1], generator=g, dtype=F64).clamp_min(0.05)
    w[0, :30] = 0.0                               # missing points
    y[0, :30] = 1e6                               # whose values must not matter
    w[1, :50] = 1.0                               # weights of exactly 1 take the moment path
    comps = torch.tensor([[0, 2], [1, 0]])
    post = exact_posteriors(pt, st, comps, y, w, theta, s, v, 2.0, pitch, roll)
    for b in range(2):
        for c in range(2):
            j = int(comps[b, c])
            mean, log_ev, var = _dense(prior, j, y[b], w[b], theta[b], s[b], v[b], 2.0, pitch, roll)
            torch.testing.assert_close(subspace_snippets(pt, st, comps[b, c], post.coeff[b, c]), mean, rtol=1e-5, atol=1e-6)
            torch.testing.assert_close(post.log_evidence[b, c], log_ev, rtol=1e-7, atol=1e-5)
            pv = exact_point_variance(st, post.chol[b, c][None])[0]
            torch.testing.assert_close(pv, var, rtol=1e-4, atol=1e-8)
    # the variance of a chosen component, recomputed from its camera and weights alone
    chosen = chosen_point_variance(pt, st, comps[:, 1], w, theta, s, v, 2.0, pitch, roll, chunk=1)
    for b in range(2):
        torch.testing.assert_close(chosen[b], exact_point_variance(st, post.chol[b, 1][None])[0])


def test_a_few_leading_directions_keep_almost_all_of_the_variance(prior_and_snippets):
    prior, x = prior_and_snippets
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, dim=60)
    G = pt.cov.reshape(prior.dim, prior.dim)
    E = st.E.reshape(prior.dim, -1)
    kept = torch.trace(E.T @ G @ E) / torch.trace(G)
    assert 0.99 < float(kept) <= 1.0 + 1e-9
    torch.testing.assert_close(E.T @ E, torch.eye(60, dtype=F64))


def _camera_case(x, idx, seed=0):
    g = torch.Generator().manual_seed(seed)
    X = x[idx].double().reshape(len(idx), -1, 3)
    theta = torch.rand(len(idx), generator=g, dtype=F64) * 6.2
    s = 100 + 50 * torch.rand(len(idx), generator=g, dtype=F64)
    v = 300 * torch.rand(len(idx), 2, generator=g, dtype=F64)
    y = project(X, theta, s, v) + 2 * torch.randn(len(idx), X.shape[1], 2, generator=g, dtype=F64)
    w = torch.ones(len(idx), X.shape[1], dtype=F64)
    w[:, ::7] = 0.3
    return y, w, theta, s, v


def test_leading_directions_reuse_the_image_terms(prior_and_snippets):
    prior, x = prior_and_snippets
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, dim=100)
    few = st.leading(pt, 30)
    direct = SubspaceTensors.from_tensors(pt, dim=30)
    torch.testing.assert_close(few.E, direct.E)
    torch.testing.assert_close(few.precision, direct.precision)
    y, w, theta, s, v = _camera_case(x, [5, 60])
    comps = torch.tensor([[2, 0, 1], [1, 2, 0]])
    sliced = component_posteriors(few, image_terms(pt, st, y, w, theta, s, v).leading(30), comps, 2.0)
    fresh = exact_posteriors(pt, direct, comps, y, w, theta, s, v, 2.0)
    torch.testing.assert_close(sliced.log_evidence, fresh.log_evidence)
    torch.testing.assert_close(sliced.coeff, fresh.coeff)


def test_point_variance_is_the_mean_diagonal_of_the_points_covariance(prior_and_snippets):
    prior, _ = prior_and_snippets
    st = SubspaceTensors.from_tensors(PriorTensors.from_prior(prior), dim=40)  # small: the packed-Gram path
    g = torch.Generator().manual_seed(1)
    A = torch.randn(3, 40, 40, generator=g, dtype=F64)
    precision = A @ A.transpose(1, 2) + 40 * torch.eye(40, dtype=F64)
    E = st.E.reshape(-1, 40)                                                  # (3P, d)
    cov = E @ torch.linalg.inv(precision) @ E.T                               # (3, 3P, 3P)
    expected = torch.diagonal(cov, dim1=1, dim2=2).reshape(3, -1, 3).mean(-1)
    got = exact_point_variance(st, torch.linalg.cholesky(precision))
    torch.testing.assert_close(got, expected, rtol=1e-10, atol=1e-14)
