"""The EM's fast E-step: closed-form component posteriors from precomputed moments.

For a fixed camera the render is linear in the snippet, so under component ``j`` of the prior
(snippet ``x = mu_j + M_j a + e`` with ``a ~ N(0, diag(lambda_j))`` and the leftover ``e``) the
posterior over the coefficients ``a`` is Gaussian. It is solved here batched over snippets x
components in the ``r``-dimensional coefficient space, with the leftover as one extra
observation variance per (snippet, component); every sum over points is a precomputed moment.
The final, exact E-step (the leftover's correlations kept) is
:mod:`motionprior.reconstruct.exact`.

Shapes: ``B`` batch (snippets x camera hypotheses), ``P = L * J`` points, ``C`` components
considered per batch element, ``r`` the prior's rank.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import torch

from ..camera import projection_matrix
from ..errors import MotionPriorError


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
        cov: ``(P, 3, P, 3)`` all of ``G``, m^2.
    """

    log_weights: torch.Tensor
    means: torch.Tensor
    basis: torch.Tensor
    variances: torch.Tensor
    noise_var: torch.Tensor
    point_cov: torch.Tensor
    cov: torch.Tensor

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
                   prior.noise_var.to(dtype), blocks, G.reshape(P, 3, P, 3))


#: Entries below which a gather of per-component tensors beats a loop over the components.
_SMALL = 1 << 21


def _component_groups(comp: torch.Tensor):
    """``(j, idx)`` for every component ``j`` in the 1-D ``comp``: the positions holding it."""
    for j in comp.unique().tolist():
        yield j, (comp == j).nonzero().flatten()


def component_snippets(pt: PriorTensors, comp: torch.Tensor, coeff: torch.Tensor) -> torch.Tensor:
    """Snippets ``mu_j + M_j a``: ``comp (B,)``, ``coeff (B, r)`` -> ``(B, P, 3)`` metres; one
    product per component present (never gathering ``(B, P, 3, r)`` bases)."""
    K, P, _, R = pt.basis.shape
    if len(comp) * 3 * P * R <= _SMALL:
        return pt.means[comp] + torch.einsum("bpkr,br->bpk", pt.basis[comp], coeff)
    out = pt.means[comp].clone()
    flat = out.view(len(comp), 3 * P)
    for j, idx in _component_groups(comp):
        flat[idx] += coeff[idx] @ pt.basis[j].reshape(3 * P, R).T
    return out


def chunks(n: int, size: int):
    """Slices of ``range(n)`` of at most ``size`` elements."""
    for s in range(0, n, size):
        yield slice(s, min(n, s + size))


def flagged_points(flag: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The flagged points of every row that has any, padded to the longest list.

    Args:
        flag: ``(B, P)`` bool.

    Returns:
        ``(rows (R,), order (R, q), valid (R, q) bool)``: the rows with a flagged point, the
        point indices (flagged first) and which of them are flagged rather than padding.
    """
    rows = flag.any(1).nonzero().flatten()
    counts = flag[rows].sum(1)
    q = int(counts.max())
    order = torch.sort(flag[rows].to(torch.int8), dim=1, descending=True, stable=True).indices[:, :q]
    return rows, order, torch.arange(q)[None] < counts[:, None]


def flagged_groups(flag: torch.Tensor, size: int = 16):
    """:func:`flagged_points` in groups of at most ``size`` rows with similar counts, each
    padded to its own longest list (a few rows with many flagged points then do not pad all
    the others).

    Yields:
        ``(rows (n,), order (n, q), valid (n, q) bool)`` per group.
    """
    rows, order, valid = flagged_points(flag)
    counts = valid.sum(1)
    by_count = counts.argsort()
    for g in chunks(len(rows), size):
        sel = by_count[g]
        q = int(counts[sel].max())
        yield rows[sel], order[sel, :q], valid[sel, :q]


@dataclass(frozen=True)
class PriorMoments:
    """Sums over points of products of the prior's per-point tensors, for the fast E-step.

    Attributes:
        MM: ``(9, K, r, r)`` ``sum_p M_pk M_pl^T`` for the 9 pairs ``(k, l)`` of coordinates.
        Mmu: ``(9, K, r)`` ``sum_p M_pk mu_pl``.
        mumu: ``(K, 9)`` ``sum_p mu_pk mu_pl``.
        leftover: ``(r + 1, P, K * 9)``: entry ``r0`` is every point's 3x3 covariance that a solve
            in the leading ``r0`` directions leaves out, ``sigma_j^2 (G_pp - sum_r M_pr M_pr^T)
            + sum_{r >= r0} lambda_jr M_pr M_pr^T`` (m^2).
        basis: ``(3 P, K, r)`` the bases laid out for one product with all of them.
        means: ``(3 P, K)`` likewise the means.
    """

    MM: torch.Tensor
    Mmu: torch.Tensor
    mumu: torch.Tensor
    leftover: torch.Tensor
    basis: torch.Tensor
    means: torch.Tensor
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def leading_basis(self, r0: int) -> torch.Tensor:
        """``(3 P, K * r0)``: :attr:`basis` in each component's ``r0`` leading directions, laid
        out for one product (built once per ``r0``, kept with these moments)."""
        if r0 not in self._cache:
            self._cache[r0] = self.basis[..., :r0].reshape(self.basis.shape[0], -1).contiguous()
        return self._cache[r0]

    @classmethod
    def from_tensors(cls, pt: PriorTensors) -> "PriorMoments":
        M, mu = pt.basis, pt.means
        K, P, _, R = M.shape
        MM = torch.einsum("jpkr,jpls->kljrs", M, M).reshape(9, K, R, R).contiguous()
        outer = torch.einsum("jpkr,jplr->pjklr", M, M)                                 # (P, K, 3, 3, R)
        base = pt.noise_var[None, :, None, None] * (pt.point_cov[:, None] - outer.sum(-1))
        weighted = outer * pt.variances[None, :, None, None, :]
        tail = torch.cat([weighted.flip(-1).cumsum(-1).flip(-1), torch.zeros_like(weighted[..., :1])], -1)
        leftover = (base[..., None] + tail).permute(4, 0, 1, 2, 3).reshape(R + 1, P, K * 9).contiguous()
        return cls(MM, torch.einsum("jpkr,jpl->kljr", M, mu).reshape(9, K, R).contiguous(),
                   torch.einsum("jpk,jpl->jkl", mu, mu).reshape(K, 9), leftover,
                   M.permute(1, 2, 0, 3).reshape(3 * P, K, R).contiguous(), mu.permute(1, 2, 0).reshape(3 * P, K).contiguous())


def _every_component(comps: torch.Tensor, K: int) -> bool:
    """Whether every row of ``comps (B, C)`` holds all ``K`` components in order."""
    return comps.shape[1] == K and bool((comps == torch.arange(K)).all())


def _per_component(pf: torch.Tensor, table: torch.Tensor, comps: torch.Tensor) -> torch.Tensor:
    """``pf (B, 9) . table[:, comps]``: ``(B, C, n)`` from ``table (9, K, n)``, one product per
    component present (never materialising ``table[:, comps]``)."""
    B, C = comps.shape
    K, n = table.shape[1:]
    if _every_component(comps, K):
        return (pf @ table.reshape(9, -1)).reshape(B, C, -1)
    if B * K * n <= _SMALL:  # a small batch: one product for all components is cheaper than a loop
        return (pf @ table.reshape(9, -1)).reshape(B, K, n)[torch.arange(B)[:, None], comps]
    out = pf.new_empty(B * C, n)
    for j, idx in _component_groups(comps.flatten()):
        out[idx] = pf[idx // C] @ table[:, j]
    return out.reshape(B, C, -1)


def _shared_patterns(flag: torch.Tensor) -> bool:
    """Whether the rows of ``flag (B, P)`` that have a flagged point repeat patterns (at most
    half of them distinct), so that sums over their points are worth sharing."""
    rows = flag[flag.any(1)]
    return len(torch.unique(rows, dim=0)) * 2 <= len(rows)


def _subtract_shared(pt, pf, missing, r0, MM, Mmu, mumu, budget: int = 1 << 22) -> None:
    """The missing points' share of the moments, subtracted in place from ``MM (B, K, r0, r0)``,
    ``Mmu (B, K, r0)`` and ``mumu (B, K)`` (every row holds every component).

    Rows with one missing pattern (e.g. the yaw starts of one window) share its sums over points
    per coordinate pair; only their camera's 9 weights ``pf (B, 9)`` differ.
    """
    K = pt.means.shape[0]
    rows = missing.any(1).nonzero().flatten()
    uniq, inv = torch.unique(missing[rows], dim=0, return_inverse=True)
    _, order, valid = flagged_points(uniq)
    members = rows[inv.argsort(stable=True)].split(torch.bincount(inv, minlength=len(uniq)).tolist())
    step = max(1, budget // (9 * K * r0 * r0))
    for u0 in range(0, len(uniq), step):
        sl = slice(u0, min(len(uniq), u0 + step))
        keep = valid[sl].to(pf.dtype)
        Mq = pt.basis[:, order[sl], :, :r0] * keep[None, :, :, None, None]              # (K, u, q, 3, r0)
        muq = pt.means[:, order[sl]] * keep[None, :, :, None]                           # (K, u, q, 3)
        n = Mq.shape[1]
        dMM = torch.einsum("juqkr,juqls->ukljrs", Mq, Mq).reshape(n, 9, -1)
        dMmu = torch.einsum("juqkr,juql->ukljr", Mq, muq).reshape(n, 9, -1)
        dmumu = torch.einsum("juqk,juql->uklj", muq, muq).reshape(n, 9, K)
        for i, idx in enumerate(members[sl]):
            p = pf[idx]
            MM[idx] -= (p @ dMM[i]).view(len(idx), K, r0, r0)
            Mmu[idx] -= (p @ dMmu[i]).view(len(idx), K, r0)
            mumu[idx] -= p @ dmumu[i]


def _subtract_missing(pt, Pu, comps, missing, r0, MM, Mmu, mumu) -> None:
    """The missing points' share of the moments of components ``comps (B, C)``, subtracted in
    place from ``MM (B, C, r0, r0)``, ``Mmu (B, C, r0)`` and ``mumu (B, C)``."""
    basis = pt.basis[..., :r0]
    for r, o, valid in flagged_groups(missing):
        cr = comps[r][:, :, None]                                                              # (n, C, 1)
        Pk = Pu[r][:, None, None] * valid.to(Pu.dtype)[:, None, :, None, None]                  # (n, 1, q, 2, 3)
        MPt = (Pk @ basis[cr, o[:, None]]).flatten(2, 3)                                       # (n, C, 2q, r0)
        muP = (Pk @ pt.means[cr, o[:, None]][..., None])[..., 0].flatten(2, 3)                 # (n, C, 2q)
        MM[r] -= MPt.transpose(-1, -2) @ MPt
        Mmu[r] -= (muP[..., None, :] @ MPt)[..., 0, :]
        mumu[r] -= (muP * muP).sum(-1)


def moment_posteriors(pt: PriorTensors, mom: PriorMoments, y: torch.Tensor, mask: torch.Tensor,
                      theta, scale, offset, sigma: float, pitch: float = 0.0, roll: float = 0.0,
                      comps: torch.Tensor | None = None,
                      rank: int | None = None, tilt: torch.Tensor | None = None
                      ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Fast E-step: the coefficient posterior of every (snippet, component) with one leftover
    variance per pair, its mean over the observed points, so every sum over points becomes a
    precomputed moment (minus the missing points' share).

    Args:
        y: ``(B, P, 2)``; mask: ``(B, P)`` bool (hard inliers); theta, scale ``(B,)``; offset ``(B, 2)``.
        comps: optional ``(B, C)`` components to evaluate; ``None`` means all ``K``.
        rank: solve in the leading ``rank`` directions of each component only, the others
            joining the leftover variance (a cheap screen; ``None`` uses all ``r``).
        tilt: ``(3, 3)`` or ``(B, 3, 3)`` camera tilt used instead of ``pitch, roll``.

    Returns:
        ``(coeff (B, C, r), log_evidence (B, C), leftover (B, C))``, the leftover variance in
        pixels^2; coefficients beyond ``rank`` are 0.
    """
    K, P = pt.means.shape[:2]
    B = y.shape[0]
    if comps is None:
        comps = torch.arange(K).expand(B, -1)
    dt = pt.means.dtype
    R = pt.variances.shape[1]
    r0 = R if rank is None else max(1, min(int(rank), R))
    y, m = y.to(dt), mask.to(dt)
    Pu = projection_matrix(theta.to(dt), torch.ones_like(scale, dtype=dt), pitch, roll, tilt=tilt)   # (B, 2, 3)
    s = scale.to(dt)
    pf = torch.einsum("bik,bil->bkl", Pu, Pu).reshape(B, 9)                              # PtP, (B, 9)
    rows_b = torch.arange(B)[:, None]
    # moments over the observed points: full moments minus the missing points' terms
    MM = _per_component(pf, (mom.MM if r0 == R else mom.MM[..., :r0, :r0]).reshape(9, K, r0 * r0), comps)
    MM = MM.reshape(B, -1, r0, r0)
    Mmu = (pf @ mom.Mmu.reshape(9, K * R)).reshape(B, K, R)[rows_b, comps, :r0]
    mumu = (pf @ mom.mumu.T)[rows_b, comps]                                              # (B, C)
    missing = ~mask
    if missing.any() and _every_component(comps, K) and _shared_patterns(missing):
        _subtract_shared(pt, pf, missing, r0, MM, Mmu, mumu)
    elif missing.any():
        _subtract_missing(pt, Pu, comps, missing, r0, MM, Mmu, mumu)
    n_obs = 2.0 * m.sum(1)                                                               # (B,)
    yt = (y - offset.to(dt)[:, None]) * m[..., None]                                     # (B, P, 2)
    z = torch.einsum("bik,bpi->bpk", Pu, yt)                                             # (B, P, 3)
    zf = z.reshape(B, P * 3)
    Mz = (zf @ mom.leading_basis(r0)).reshape(B, K, r0)[rows_b, comps]  # a screen: its leading directions only
    ymu = (zf @ mom.means)[rows_b, comps]
    yy = (yt * yt).sum((1, 2))                                                           # (B,)
    # one leftover variance per (snippet, component): the observed points' share of what the
    # rank-r0 solve leaves out, as a mean over observed coordinates
    V = (m @ mom.leftover[r0]).reshape(B, K, 9)
    left = (V * pf[:, None]).sum(-1)[rows_b, comps]
    left = (s[:, None] ** 2 * left / n_obs.clamp_min(1)[:, None]).clamp_min(0)
    prec = 1.0 / (sigma ** 2 + left)                                                     # (B, C)
    lam = pt.variances[comps][..., :r0]
    gram = MM.mul_(prec[..., None, None] * s[:, None, None, None] ** 2)                  # in place: big
    gram.diagonal(dim1=-2, dim2=-1).add_(1.0 / lam)
    h = prec[..., None] * s[:, None, None] * (Mz - s[:, None, None] * Mmu)
    quad = prec * (yy[:, None] - 2 * s[:, None] * ymu + s[:, None] ** 2 * mumu)
    chol, coeff, hch = gaussian_solve(gram, h)
    logdet = -n_obs[:, None] * prec.log() + lam.log().sum(-1) + 2.0 * torch.log(
        torch.diagonal(chol, dim1=-2, dim2=-1)).sum(-1)
    log_evidence = -0.5 * (quad - hch + logdet + n_obs[:, None] * math.log(2 * math.pi))
    if r0 < R:
        coeff = torch.cat([coeff, coeff.new_zeros(*coeff.shape[:-1], R - r0)], -1)
    return coeff, log_evidence, left


#: On the CPU, factors larger than this are split in two (:func:`cholesky_ex`).
_UNTHREADED = 128


def cholesky_ex(A: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``torch.linalg.cholesky_ex`` of ``A (..., n, n)`` (lower factor, ``info``), on the CPU in
    blocks of at most :data:`_UNTHREADED` for large ``n``.

    MKL threads its factor above that size, and on small matrices the threads cost more than
    they give (a 150 x 150 factor: 350 against 105 us per matrix with 2 threads against 1,
    measured here); a block factor, a triangular solve and one batched product keep the same
    factor (to rounding) on one thread. Smaller ones are factored as upper factors and
    transposed (a view: ``L`` need not be contiguous). ``info`` is as ``cholesky_ex``'s: 0 where
    ``A`` is positive definite.

    Example:
        >>> A = torch.eye(200, dtype=torch.float64).expand(3, 200, 200) * 4.0
        >>> L, info = cholesky_ex(A)
        >>> bool(torch.allclose(L, 2.0 * torch.eye(200, dtype=torch.float64))), info.tolist()
        (True, [0, 0, 0])
    """
    n = A.shape[-1]
    if A.device.type != "cpu":
        return torch.linalg.cholesky_ex(A)
    if n <= _UNTHREADED:  # the upper factor of the symmetric A, transposed: 2-5 % faster on a whole lift
        U, info = torch.linalg.cholesky_ex(A, upper=True)
        return U.transpose(-1, -2), info
    m = n // 2
    L11, info1 = cholesky_ex(A[..., :m, :m])
    L21t = torch.linalg.solve_triangular(L11, A[..., m:, :m].transpose(-1, -2), upper=False)  # L21^T
    L22, info2 = cholesky_ex(A[..., m:, m:] - L21t.transpose(-1, -2) @ L21t)
    L = A.new_zeros(A.shape)
    L[..., :m, :m] = L11
    L[..., m:, :m] = L21t.transpose(-1, -2)
    L[..., m:, m:] = L22
    return L, torch.where(info1 != 0, info1, torch.where(info2 != 0, info2 + m, info2))


def gaussian_solve(precision: torch.Tensor, h: torch.Tensor):
    """``(L, c, h . c)`` for ``c = precision^-1 h``: ``precision (..., n, n)`` SPD, ``h (..., n)``.

    :func:`cholesky_ex` skips the per-matrix error check of ``cholesky`` (about 1.6x faster on
    small batched matrices); a failed factor is reported once for the batch.
    """
    L, info = cholesky_ex(precision)
    if bool((info != 0).any()):
        raise MotionPriorError(f"a posterior precision is not positive definite ({int((info != 0).sum())} of "
                               f"{info.numel()} matrices); the prior's variances may be degenerate")
    u = torch.linalg.solve_triangular(L, h[..., None], upper=False)   # two solves beat cholesky_solve
    c = torch.linalg.solve_triangular(L.transpose(-1, -2), u, upper=True)[..., 0]
    return L, c, (u[..., 0] ** 2).sum(-1)


_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _entry(prior):
    key = tuple((b.data_ptr(), b._version, b.dtype, str(b.device)) for b in prior.buffers())
    hit = _CACHE.get(prior)
    if hit is None or hit[0] != key:
        pt = PriorTensors.from_prior(prior)
        hit = (key, pt, PriorMoments.from_tensors(pt), {})
        _CACHE[prior] = hit
    return hit


def derived(prior, name, make):
    """``make(pt)`` of the prior's :class:`PriorTensors`, cached under ``name`` with them and
    recomputed only when one of the prior's buffers changes."""
    hit = _entry(prior)
    if name not in hit[3]:
        hit[3][name] = make(hit[1])
    return hit[3][name]


def prior_tensors(prior, exact_dim: int | None = None):
    """:class:`PriorTensors` and :class:`PriorMoments` of ``prior`` (and, with ``exact_dim``, its
    :class:`~motionprior.reconstruct.exact.SubspaceTensors` as a third item), computed once per
    prior and recomputed only when one of its buffers changes (every ``reconstruct`` call needs
    them)."""
    from .exact import SubspaceTensors

    hit = _entry(prior)
    if exact_dim is None:
        return hit[1], hit[2]
    return hit[1], hit[2], derived(prior, ("subspace", exact_dim), lambda pt: SubspaceTensors.from_tensors(pt, exact_dim))
