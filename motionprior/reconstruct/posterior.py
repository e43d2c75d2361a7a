"""Closed-form component posteriors of a snippet under a fixed orthographic camera.

For a fixed camera the render is linear in the snippet, so under component ``j`` of the prior
(snippet ``x = mu_j + M_j a + e`` with ``a ~ N(0, diag(lambda_j))`` and the leftover ``e``) the
posterior over the coefficients ``a`` is Gaussian. It is solved here batched over snippets x
components in the ``r``-dimensional coefficient space; the leftover ``e`` enters as extra
per-coordinate observation variance (its exact marginal variance, dropping correlations).

Shapes: ``B`` batch (snippets x camera hypotheses), ``P = L * J`` points, ``C`` components
considered per batch element, ``r`` the prior's rank.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import torch

from ..camera import projection_matrix


@dataclass(frozen=True)
class PriorTensors:
    """The prior's statistics in snippet space, laid out per point.

    Attributes:
        log_weights: ``(K,)``.
        means: ``(K, P, 3)`` component means, metres.
        basis: ``(K, P, 3, r)`` ``M_j``, metres per unit coefficient.
        variances: ``(K, r)`` coefficient variances.
        noise_var: ``(K,)`` leftover variance factor ``sigma_j^2``.
        point_cov: ``(P, 3, 3)`` diagonal blocks of the whitening covariance ``G``.
    """

    log_weights: torch.Tensor
    means: torch.Tensor
    basis: torch.Tensor
    variances: torch.Tensor
    noise_var: torch.Tensor
    point_cov: torch.Tensor

    @classmethod
    def from_prior(cls, prior, dtype=torch.float64) -> "PriorTensors":
        K, D, r = prior.num_components, prior.dim, prior.rank
        P = D // 3
        A = prior.unwhitener.to(dtype)
        means = prior.mean_snippets().to(dtype).reshape(K, P, 3)
        basis = torch.einsum("de,ker->kdr", A, prior.bases.to(dtype)).reshape(K, P, 3, r)
        G = A @ A.T
        idx = torch.arange(P)
        blocks = G.reshape(P, 3, P, 3)[idx, :, idx, :]  # (P, 3, 3)
        return cls(prior.log_weights.to(dtype), means, basis, prior.variances.to(dtype),
                   prior.noise_var.to(dtype), blocks)


@dataclass
class ComponentPosterior:
    """Posterior of the coefficients for each (batch element, component).

    Attributes:
        coeff: ``(B, C, r)`` posterior means of ``a``.
        chol: ``(B, C, r, r)`` Cholesky factor of the posterior precision.
        log_evidence: ``(B, C)`` ``log p(y | j, camera)`` (nats), without ``log pi_j``.
        snippet: ``(B, C, P, 3)`` posterior-mean snippets, metres, world (canonical) frame.
        leftover: ``(B, C, P)`` image variance of each point from the leftover, pixels^2
            (mean of its two coordinates).
    """

    coeff: torch.Tensor
    chol: torch.Tensor
    log_evidence: torch.Tensor
    snippet: torch.Tensor
    leftover: torch.Tensor


def component_posteriors(pt: PriorTensors, comps: torch.Tensor, y: torch.Tensor, w: torch.Tensor,
                         theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor,
                         sigma: float, pitch: float = 0.0, roll: float = 0.0) -> ComponentPosterior:
    """Closed-form posteriors of components ``comps`` for fixed cameras.

    Args:
        pt: the prior, see :class:`PriorTensors`.
        comps: ``(B, C)`` component indices per batch element.
        y: ``(B, P, 2)`` observed pixels (values where ``w == 0`` are ignored).
        w: ``(B, P)`` inlier weights in [0, 1]; 0 drops a point (missing or outlier).
        theta, scale: ``(B,)`` yaw (radians) and pixels per metre.
        offset: ``(B, 2)`` image translation, pixels.
        sigma: inlier noise, pixels.

    Returns:
        :class:`ComponentPosterior`.
    """
    dt = pt.means.dtype
    y, w = y.to(dt), w.to(dt)
    Pm = projection_matrix(theta.to(dt), scale.to(dt), pitch, roll)          # (B, 2, 3)
    Pu = projection_matrix(theta.to(dt), torch.ones_like(scale, dtype=dt), pitch, roll)
    mu = pt.means[comps]                                                    # (B, C, P, 3)
    M = pt.basis[comps]                                                     # (B, C, P, 3, r)
    Bm = torch.einsum("bik,bcpkr->bcpir", Pm, M)                            # (B, C, P, 2, r)
    pred = torch.einsum("bik,bcpk->bcpi", Pm, mu) + offset.to(dt)[:, None, None, :]
    resid = torch.where(w[:, None, :, None] > 0, y[:, None] - pred, torch.zeros_like(pred))
    # leftover variance of each observed coordinate: sigma_j^2 (s^2 P G_pp P^T - |B_pc|^2)
    g = torch.einsum("bik,pkl,bil->bpi", Pu, pt.point_cov, Pu) * scale.to(dt)[:, None, None] ** 2
    left = (pt.noise_var[comps][:, :, None, None] * (g[:, None] - (Bm * Bm).sum(-1))).clamp_min(0)
    prec = w[:, None, :, None] / (sigma ** 2 + w[:, None, :, None] * left)  # (B, C, P, 2)
    lam = pt.variances[comps]                                               # (B, C, r)
    gram = torch.einsum("bcpir,bcpi,bcpis->bcrs", Bm, prec, Bm)
    gram = gram + torch.diag_embed(1.0 / lam)
    h = torch.einsum("bcpir,bcpi,bcpi->bcr", Bm, prec, resid)
    chol = torch.linalg.cholesky(gram)
    coeff = torch.cholesky_solve(h[..., None], chol)[..., 0]
    observed = (w > 0).to(dt)[:, None, :, None].expand_as(prec)
    n_obs = observed.sum((2, 3))
    log_var_obs = torch.where(observed > 0, -torch.log(prec.clamp_min(1e-300)), torch.zeros_like(prec))
    logdet = log_var_obs.sum((2, 3)) + lam.log().sum(-1) + 2.0 * torch.log(torch.diagonal(chol, dim1=-2, dim2=-1)).sum(-1)
    quad = (prec * resid * resid).sum((2, 3)) - (h * coeff).sum(-1)
    log_evidence = -0.5 * (quad + logdet + n_obs * math.log(2 * math.pi))
    snippet = mu + torch.einsum("bcpkr,bcr->bcpk", M, coeff)
    return ComponentPosterior(coeff, chol, log_evidence, snippet, left.mean(-1))


def posterior_point_variance(pt: PriorTensors, comps: torch.Tensor, chol: torch.Tensor) -> torch.Tensor:
    """Posterior variance per point, ``(B, P)`` m^2 (the trace of its 3x3 covariance over 3).

    Args:
        comps: ``(B,)`` the chosen component of each batch element.
        chol: ``(B, r, r)`` its posterior-precision Cholesky factor.
    """
    M = pt.basis[comps]                                                     # (B, P, 3, r)
    eye = torch.eye(chol.shape[-1], dtype=chol.dtype, device=chol.device).expand_as(chol)
    cov_a = torch.cholesky_solve(eye, chol)                                 # (B, r, r)
    var = torch.einsum("bpkr,brs,bpks->bp", M, cov_a, M)
    return var / 3.0


def residual_correction(pt: PriorTensors, comps: torch.Tensor, x: torch.Tensor, y: torch.Tensor,
                        w: torch.Tensor, theta, scale, offset, sigma: float, pitch: float = 0.0,
                        roll: float = 0.0) -> torch.Tensor:
    """Add the posterior mean of the leftover ``e`` (outside the rank-r basis) to snippets.

    Each point's leftover is inferred from its own image residual through its 3x3 leftover
    covariance ``sigma_j^2 (G_pp - M_p M_p^T)`` (correlations between points are dropped), so the
    observed coordinates are matched down to the noise level.

    Args:
        comps: ``(B,)``; x: ``(B, P, 3)`` snippets; y: ``(B, P, 2)``; w: ``(B, P)`` weights.

    Returns:
        ``(B, P, 3)`` corrected snippets (missing points unchanged).
    """
    dt = x.dtype
    Pm = projection_matrix(theta.to(dt), scale.to(dt), pitch, roll)        # (B, 2, 3)
    M = pt.basis[comps]                                                    # (B, P, 3, r)
    cov3 = pt.noise_var[comps][:, None, None, None] * (pt.point_cov[None] - M @ M.transpose(-1, -2))
    resid = y.to(dt) - (torch.einsum("bik,bpk->bpi", Pm, x) + offset.to(dt)[:, None])
    cp = torch.einsum("bpkl,bil->bpki", cov3, Pm)                           # (B, P, 3, 2)
    S = torch.einsum("bik,bpkj->bpij", Pm, cp)                             # (B, P, 2, 2)
    noise = sigma ** 2 / w.clamp_min(1e-12)
    S = S + noise[..., None, None] * torch.eye(2, dtype=dt)
    e = torch.einsum("bpki,bpi->bpk", cp, torch.linalg.solve(S, resid[..., None])[..., 0])
    return x + torch.where(w[..., None] > 0, e, torch.zeros_like(e))


@dataclass(frozen=True)
class PriorMoments:
    """Sums over points of products of the prior's per-point tensors, for the fast E-step.

    Attributes:
        MM: ``(K, 3, 3, r, r)`` ``sum_p M_pk M_pl^T``.
        Mmu: ``(K, 3, 3, r)`` ``sum_p M_pk mu_pl``.
        mumu: ``(K, 3, 3)`` ``sum_p mu_pk mu_pl``.
        G: ``(3, 3)`` ``sum_p G_pp``.
    """

    MM: torch.Tensor
    Mmu: torch.Tensor
    mumu: torch.Tensor
    G: torch.Tensor

    @classmethod
    def from_tensors(cls, pt: PriorTensors) -> "PriorMoments":
        M, mu = pt.basis, pt.means
        return cls(torch.einsum("jpkr,jpls->jklrs", M, M), torch.einsum("jpkr,jpl->jklr", M, mu),
                   torch.einsum("jpk,jpl->jkl", mu, mu), pt.point_cov.sum(0))


def moment_posteriors(pt: PriorTensors, mom: PriorMoments, y: torch.Tensor, mask: torch.Tensor,
                      theta, scale, offset, sigma: float, pitch: float = 0.0, roll: float = 0.0,
                      comps: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Fast E-step over all ``K`` components: :func:`component_posteriors` with one leftover
    variance per (snippet, component), its mean over the observed points, so every sum over
    points becomes a precomputed moment (minus the missing points' share).

    Args:
        y: ``(B, P, 2)``; mask: ``(B, P)`` bool (hard inliers); theta, scale ``(B,)``; offset ``(B, 2)``.
        comps: optional ``(B, C)`` components to evaluate; ``None`` means all ``K``.

    Returns:
        ``(coeff (B, C, r), log_evidence (B, C), leftover (B, C))``, the leftover variance in
        pixels^2.
    """
    if comps is None:
        comps = torch.arange(pt.means.shape[0]).expand(y.shape[0], -1)
    dt = pt.means.dtype
    y, m = y.to(dt), mask.to(dt)
    Pu = projection_matrix(theta.to(dt), torch.ones_like(scale, dtype=dt), pitch, roll)   # (B, 2, 3)
    s = scale.to(dt)
    PtP = torch.einsum("bik,bil->bkl", Pu, Pu)                                           # (B, 3, 3)
    missing = ~mask
    # moments over the observed points: full moments minus the missing points' terms
    # contract with every component's moments (cheap), then keep the asked-for ones
    rows_b = torch.arange(y.shape[0])[:, None]
    MM = torch.einsum("bkl,jklrs->bjrs", PtP, mom.MM)[rows_b, comps]
    Mmu = torch.einsum("bkl,jklr->bjr", PtP, mom.Mmu)[rows_b, comps]
    mumu = torch.einsum("bkl,jkl->bj", PtP, mom.mumu)[rows_b, comps]
    gsum = torch.einsum("bkl,kl->b", PtP, mom.G)
    if missing.any():
        rows = missing.any(1).nonzero().flatten()
        counts = missing[rows].sum(1)
        q = int(counts.max())
        # the missing points of each row, padded to the longest list with weight 0
        order = torch.sort(missing[rows].to(torch.int8), dim=1, descending=True, stable=True).indices[:, :q]
        mw = (torch.arange(q)[None] < counts[:, None]).to(dt)                                  # (R, q)
        cr = comps[rows]                                                                       # (R, C)
        Mq = pt.basis[cr[:, :, None], order[:, None, :]]                                       # (R, C, q, 3, r)
        muq = pt.means[cr[:, :, None], order[:, None, :]]                                      # (R, C, q, 3)
        MPt = torch.einsum("bik,bjqkr->bjqir", Pu[rows], Mq)                                   # (R, C, q, 2, r)
        muP = torch.einsum("bik,bjqk->bjqi", Pu[rows], muq)                                    # (R, C, q, 2)
        MM[rows] -= torch.einsum("bjqir,bq,bjqis->bjrs", MPt, mw, MPt)
        Mmu[rows] -= torch.einsum("bjqir,bq,bjqi->bjr", MPt, mw, muP)
        mumu[rows] -= torch.einsum("bjqi,bq,bjqi->bj", muP, mw, muP)
        gsum[rows] -= torch.einsum("bik,bqkl,bil,bq->b", Pu[rows], pt.point_cov[order], Pu[rows], mw)
    n_obs = 2.0 * m.sum(1)                                                               # (B,)
    yt = (y - offset.to(dt)[:, None]) * m[..., None]                                     # (B, P, 2)
    z = torch.einsum("bik,bpi->bpk", Pu, yt)                                             # (B, P, 3)
    Mz = torch.einsum("jpkr,bpk->bjr", pt.basis, z)[rows_b, comps]                      # (B, C, r)
    ymu = torch.einsum("jpk,bpk->bj", pt.means, z)[rows_b, comps]
    yy = (yt * yt).sum((1, 2))                                                           # (B,)
    # one leftover variance per (snippet, component): mean over observed coordinates
    trace_B = s[:, None] ** 2 * torch.diagonal(MM, dim1=-2, dim2=-1).sum(-1)             # (B, K)
    left = pt.noise_var[comps] * (s[:, None] ** 2 * gsum[:, None] - trace_B) / n_obs.clamp_min(1)[:, None]
    prec = 1.0 / (sigma ** 2 + left.clamp_min(0))                                        # (B, C)
    lam = pt.variances[comps]                                                             # (B, C, r)
    gram = prec[..., None, None] * s[:, None, None, None] ** 2 * MM + torch.diag_embed(1.0 / lam)
    h = prec[..., None] * s[:, None, None] * (Mz - s[:, None, None] * Mmu)
    quad = prec * (yy[:, None] - 2 * s[:, None] * ymu + s[:, None] ** 2 * mumu)
    chol = torch.linalg.cholesky(gram)
    coeff = torch.cholesky_solve(h[..., None], chol)[..., 0]
    logdet = -n_obs[:, None] * prec.log() + lam.log().sum(-1) + 2.0 * torch.log(
        torch.diagonal(chol, dim1=-2, dim2=-1)).sum(-1)
    log_evidence = -0.5 * (quad - (h * coeff).sum(-1) + logdet + n_obs[:, None] * math.log(2 * math.pi))
    return coeff, log_evidence, left.clamp_min(0)


_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def prior_tensors(prior) -> tuple[PriorTensors, PriorMoments]:
    """:class:`PriorTensors` and :class:`PriorMoments` of ``prior``, computed once per prior and
    recomputed only when one of its buffers changes (every ``reconstruct`` call needs them)."""
    key = tuple((b.data_ptr(), b._version, b.dtype, str(b.device)) for b in prior.buffers())
    hit = _CACHE.get(prior)
    if hit is not None and hit[0] == key:
        return hit[1], hit[2]
    pt = PriorTensors.from_prior(prior)
    mom = PriorMoments.from_tensors(pt)
    _CACHE[prior] = (key, pt, mom)
    return pt, mom
