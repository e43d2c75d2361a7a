"""The accurate final E-step: each component's posterior with its dense covariance.

Component ``j`` models a snippet as ``x ~ N(mu_j, S_j)`` with the dense covariance
``S_j = M_j (Lambda_j - s_j^2) M_j^T + s_j^2 G``: its rank-r part plus a leftover shaped by the
global covariance ``G`` that the prior whitens with. The leftover's correlations between points
carry much of what a 2D view says about depth (on held-out CMU walks, dropping them doubles the
error at the true camera), so this solve keeps them. It works in the ``d`` leading directions
``E`` of ``G`` (``x = mu_j + E c``; the rest of ``G`` holds under 0.1 % of the variance at
``d = 150`` on CMU), where every component is a full Gaussian with precision ``Pi_j``. The
image term ``E^T H^T N^-1 H E`` is shared by all components and, like every sum over points,
comes from precomputed moments minus the share of the points whose weight is not 1.

The EM's camera search uses the cheaper
:func:`~motionprior.reconstruct.posterior.moment_posteriors`.

Shapes: ``B`` batch (snippets x hypotheses), ``C`` components per batch element, ``P = L * J``
points, ``d`` the subspace dimension.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import torch

from ..camera import projection_matrix
from .posterior import PriorTensors, chunks, flagged_groups, gaussian_solve

#: Weights within this of 1 count as 1; smaller ones (missing, outliers) get an exact correction.
WEIGHT_TOL = 1e-3


#: Largest :meth:`SubspaceTensors.point_gram` kept (entries; 2^22 float64 = 32 MiB).
_GRAM_ENTRIES = 1 << 22


def effective_weights(w: torch.Tensor) -> torch.Tensor:
    """Inlier weights ``(..., P)`` as the exact E-step uses them: within :data:`WEIGHT_TOL` of 1
    they are 1, and none is below 0."""
    return torch.where(w > 1 - WEIGHT_TOL, torch.ones_like(w), w.clamp_min(0))


@dataclass(frozen=True)
class SubspaceTensors:
    """The prior in the leading directions of its global covariance.

    Attributes:
        E: ``(P, 3, d)`` orthonormal directions (metres per unit ``c``).
        precision: ``(K, d, d)`` ``Pi_j``, the inverse of ``E^T S_j E``.
        logdet_cov: ``(K,)`` ``log det(E^T S_j E)``.
        EE: ``(3, 3, d, d)`` ``sum_p E_pk E_pl^T``.
        Emu: ``(K, 3, 3, d)`` ``sum_p E_pk mu_jpl``.
        mumu: ``(K, 3, 3)`` ``sum_p mu_jpk mu_jpl``.
        g: ``(d,)`` the global covariance's variances along ``E``, m^2.
    """

    E: torch.Tensor
    precision: torch.Tensor
    logdet_cov: torch.Tensor
    EE: torch.Tensor
    Emu: torch.Tensor
    mumu: torch.Tensor
    g: torch.Tensor
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @classmethod
    def from_tensors(cls, pt: PriorTensors, dim: int = 150) -> "SubspaceTensors":
        P = pt.means.shape[1]
        G = pt.cov.reshape(3 * P, 3 * P)
        evals, evecs = torch.linalg.eigh(G)
        d = max(1, min(int(dim), 3 * P))
        return cls._in_directions(pt, evecs[:, -d:].flip(1), evals[-d:].flip(0))

    def point_gram(self) -> tuple[torch.Tensor, torch.Tensor]:
        """``(rows, cols)`` of the upper triangle of a ``(d, d)`` matrix and ``(P, n)`` every
        point's ``sum_k E_pk E_pk^T`` on it (off-diagonal entries doubled), so that
        ``tr(E_p S E_p^T)`` of a symmetric ``S`` is one product with its packed triangle.
        Computed once, kept with these tensors."""
        if "gram" not in self._cache:
            d = self.E.shape[-1]
            i, j = torch.triu_indices(d, d)
            G = torch.einsum("pki,pkj->pij", self.E, self.E)[:, i, j]
            self._cache["gram"] = (i, j, G * torch.where(i == j, 1.0, 2.0).to(G.dtype))
        return self._cache["gram"]

    def leading(self, pt: PriorTensors, dim: int) -> "SubspaceTensors":
        """The same prior in the first ``dim`` of these directions: its image terms are the
        leading blocks of these (:meth:`ImageTerms.leading`). ``pt`` is the prior these were
        built from; the result is kept with these, one per ``dim``.

        Example:
            >>> import torch, motionprior as mp
            >>> from motionprior.reconstruct.posterior import PriorTensors
            >>> x = torch.randn(200, 660, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
            >>> prior = mp.SnippetPrior(mp.PriorConfig(num_components=2, rank=5, kmeans_restarts=1)).fit(x)
            >>> pt = PriorTensors.from_prior(prior); st = SubspaceTensors.from_tensors(pt, dim=40)
            >>> few = st.leading(pt, 10)
            >>> few.precision.shape, bool(torch.equal(few.E, st.E[..., :10]))
            (torch.Size([2, 10, 10]), True)
        """
        d = max(1, min(int(dim), self.E.shape[-1]))
        if d not in self._cache:
            self._cache[d] = SubspaceTensors._in_directions(pt, self.E.reshape(-1, self.E.shape[-1])[:, :d],
                                                              self.g[:d])
        return self._cache[d]

    @classmethod
    def _in_directions(cls, pt: PriorTensors, E: torch.Tensor, g: torch.Tensor) -> "SubspaceTensors":
        """From orthonormal directions ``E (3P, d)`` of the global covariance, variances ``g (d,)``."""
        P, d = pt.means.shape[1], E.shape[1]
        M = pt.basis.reshape(pt.basis.shape[0], 3 * P, -1)                     # (K, 3P, r)
        ME = M.transpose(1, 2) @ E                                             # (K, r, d)
        s2 = pt.noise_var
        lam = pt.variances - s2[:, None]
        cov = torch.einsum("krd,kr,kre->kde", ME, lam, ME) + s2[:, None, None] * torch.diag(g)
        L = torch.linalg.cholesky(cov)
        eye = torch.eye(d, dtype=cov.dtype).expand_as(cov)
        prec = torch.cholesky_solve(eye, L)
        prec = 0.5 * (prec + prec.transpose(1, 2))
        Ep = E.reshape(P, 3, d)
        return cls(Ep, prec, 2.0 * torch.log(torch.diagonal(L, dim1=1, dim2=2)).sum(1),
                   torch.einsum("pkd,ple->klde", Ep, Ep), torch.einsum("pkd,jpl->jkld", Ep, pt.means),
                   torch.einsum("jpk,jpl->jkl", pt.means, pt.means), g)


@dataclass
class ExactPosterior:
    """Attributes:
        coeff: ``(B, C, d)`` posterior means of ``c``; :func:`subspace_snippets` turns them
            into snippets (only for the components kept, which saves most of the cost).
        log_evidence: ``(B, C)`` ``log p(y | j, camera)``, nats (without ``log pi_j``).
        chol: ``(B, C, d, d)`` Cholesky factor of the posterior precision of ``c``.
    """

    coeff: torch.Tensor
    log_evidence: torch.Tensor
    chol: torch.Tensor


def subspace_snippets(pt: PriorTensors, st: SubspaceTensors, comps: torch.Tensor, coeff: torch.Tensor) -> torch.Tensor:
    """Snippets ``mu_j + E c``: ``comps (...)``, ``coeff (..., d)`` -> ``(..., P, 3)`` metres."""
    return pt.means[comps] + torch.einsum("pkd,...d->...pk", st.E, coeff)


@dataclass
class ImageTerms:
    """The image's share of the exact E-step for ``B`` batch elements, shared by all their
    components: the sums over weighted points that :func:`component_posteriors` combines with
    each component's precision. Index it (``terms[c]``) to take some batch elements.

    Attributes:
        img: ``(B, d, d)`` ``E^T H^T W H E`` for unit scale (``W`` the inlier weights).
        Emu: ``(B, K, d)`` and mumu ``(B, K)``: the same moments with the component means.
        Ez: ``(B, d)``, zmu ``(B, K)``, yy ``(B,)``: the weighted image points' moments.
        scale: ``(B,)`` pixels per metre.
        log_w: ``(B,)`` ``sum log w`` over the observed coordinates (the noise covariance
            ``sigma^2 / w`` has ``log det = n_obs log sigma^2 - log_w``).
        n_obs: ``(B,)`` observed coordinates.

    The terms do not depend on ``sigma``; :func:`component_posteriors` applies it.
    """

    img: torch.Tensor
    Emu: torch.Tensor
    mumu: torch.Tensor
    Ez: torch.Tensor
    zmu: torch.Tensor
    yy: torch.Tensor
    scale: torch.Tensor
    log_w: torch.Tensor
    n_obs: torch.Tensor

    def __getitem__(self, idx) -> "ImageTerms":
        return ImageTerms(*(getattr(self, f.name)[idx] for f in fields(self)))

    def leading(self, dim: int) -> "ImageTerms":
        """The terms in the first ``dim`` directions (for :meth:`SubspaceTensors.leading`)."""
        return replace(self, img=self.img[:, :dim, :dim], Emu=self.Emu[..., :dim], Ez=self.Ez[:, :dim])


def _subtract_low_weight(img, Emu, mumu, Pu, E, means, w, low) -> None:
    """Subtract ``(1 - w)`` times the low-weight points' terms from ``img (B, d, d)``,
    ``Emu (B, K, d)`` and ``mumu (B, K)`` in place."""
    for r, o, valid in flagged_groups(low):
        n, q = o.shape
        # the 2q projected coordinates in (image axis, point) order throughout
        dw = ((1 - w[r].gather(1, o)) * valid.to(w.dtype)).repeat(1, 2)                    # (n, 2q)
        PE = torch.bmm(Pu[r], E[o].transpose(1, 2).reshape(n, 3, -1)).view(n, 2 * q, -1)   # (n, 2q, d)
        Pmu = torch.einsum("knqj,nij->nkiq", means[:, o], Pu[r]).reshape(n, -1, 2 * q)    # (n, K, 2q)
        PEw = PE * dw[..., None]
        img.index_add_(0, r, torch.bmm(PEw.transpose(1, 2), PE), alpha=-1)
        Emu.index_add_(0, r, Pmu @ PEw, alpha=-1)
        mumu.index_add_(0, r, (Pmu * Pmu * dw[:, None]).sum(-1), alpha=-1)


def image_terms(pt: PriorTensors, st: SubspaceTensors, y: torch.Tensor, w: torch.Tensor, theta: torch.Tensor,
                scale: torch.Tensor, offset: torch.Tensor, pitch: float = 0.0, roll: float = 0.0,
                tilt: torch.Tensor | None = None) -> ImageTerms:
    """:class:`ImageTerms` of ``B`` batch elements (arguments as in :func:`exact_posteriors`).

    Every sum over points comes from the precomputed moments of :class:`SubspaceTensors`
    minus ``(1 - w)`` times the low-weight points' own terms.
    """
    dt = pt.means.dtype
    B, P = w.shape
    y, w = y.to(dt), effective_weights(w.to(dt))
    s = scale.to(dt)
    Pu = projection_matrix(theta.to(dt), torch.ones_like(s), pitch, roll, tilt=tilt)  # (B, 2, 3)
    PtP = torch.einsum("bik,bil->bkl", Pu, Pu)
    E = st.E
    img = torch.einsum("bkl,klde->bde", PtP, st.EE)                                  # (B, d, d)
    Emu = torch.einsum("bkl,jkld->bjd", PtP, st.Emu)                                 # (B, K, d)
    mumu = torch.einsum("bkl,jkl->bj", PtP, st.mumu)                                 # (B, K)
    low = w < 1
    if low.any():
        _subtract_low_weight(img, Emu, mumu, Pu, E, pt.means, w, low)
    v = offset.to(dt)[:, None]
    yt = (y - v) * w[..., None]                                                      # w (y - v)
    z = torch.einsum("bik,bpi->bpk", Pu, yt).reshape(B, 3 * P)                      # H^T N y / s, x sigma^2
    on = w > 0
    log_w = 2.0 * torch.where(on, torch.log(w.clamp_min(1e-300)), torch.zeros_like(w)).sum(1)
    return ImageTerms(img, Emu, mumu, z @ E.reshape(3 * P, -1), z @ pt.means.reshape(pt.means.shape[0], 3 * P).T,
                      (yt * (y - v)).sum((1, 2)), s, log_w, 2.0 * on.to(dt).sum(1))


def component_posteriors(st: SubspaceTensors, terms: ImageTerms, comps: torch.Tensor, sigma: float) -> ExactPosterior:
    """Posterior means and evidences of components ``comps (B, C)`` given the image terms of
    their ``B`` batch elements (one batched Cholesky solve of ``(B, C, d, d)``)."""
    B = comps.shape[0]
    rows_b = torch.arange(B)[:, None]
    Emu, mumu, zmu = terms.Emu[rows_b, comps], terms.mumu[rows_b, comps], terms.zmu[rows_b, comps]
    s = terms.scale
    inv = 1.0 / sigma ** 2
    d = terms.img.shape[-1]
    Xi = st.precision.index_select(0, comps.flatten()).view(*comps.shape, d, d)     # (B, C, d, d)
    Xi += ((inv * s[:, None, None] ** 2) * terms.img)[:, None]                       # in place: Xi is big
    b = inv * s[:, None, None] * (terms.Ez[:, None] - s[:, None, None] * Emu)       # (B, C, d)
    quad = inv * (terms.yy[:, None] - 2 * s[:, None] * zmu + s[:, None] ** 2 * mumu)
    L, c, bc = gaussian_solve(Xi, b)
    logdet_noise = terms.n_obs * math.log(sigma ** 2) - terms.log_w
    logdet = logdet_noise[:, None] + st.logdet_cov[comps] + 2.0 * torch.log(
        torch.diagonal(L, dim1=-2, dim2=-1)).sum(-1)
    log_evidence = -0.5 * (quad - bc + logdet + terms.n_obs[:, None] * math.log(2 * math.pi))
    return ExactPosterior(c, log_evidence, L)


def exact_posteriors(pt: PriorTensors, st: SubspaceTensors, comps: torch.Tensor, y: torch.Tensor,
                     w: torch.Tensor, theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor,
                     sigma: float, pitch: float = 0.0, roll: float = 0.0,
                     tilt: torch.Tensor | None = None) -> ExactPosterior:
    """Posterior means and evidences of components ``comps`` under their dense covariances:
    :func:`image_terms`, then :func:`component_posteriors`.

    Example:
        >>> import torch, motionprior as mp
        >>> from motionprior.reconstruct.posterior import PriorTensors
        >>> x = torch.randn(200, 660, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
        >>> prior = mp.SnippetPrior(mp.PriorConfig(num_components=2, rank=5, kmeans_restarts=1)).fit(x)
        >>> pt = PriorTensors.from_prior(prior); st = SubspaceTensors.from_tensors(pt, dim=40)
        >>> y = torch.zeros(1, 220, 2, dtype=torch.float64); w = torch.ones(1, 220, dtype=torch.float64)
        >>> one = torch.ones(1, dtype=torch.float64)
        >>> post = exact_posteriors(pt, st, torch.tensor([[0, 1]]), y, w, one, 100 * one, 0 * y[:, 0], 2.0)
        >>> post.coeff.shape, post.log_evidence.shape
        (torch.Size([1, 2, 40]), torch.Size([1, 2]))

    Args:
        pt, st: the prior's :class:`PriorTensors` and :class:`SubspaceTensors`.
        comps: ``(B, C)`` components per batch element.
        y: ``(B, P, 2)`` pixels; w: ``(B, P)`` inlier weights in [0, 1] (0 = missing): a point's
            noise variance is ``sigma^2 / w`` (weights within :data:`WEIGHT_TOL` of 1 count as 1).
        theta, scale: ``(B,)`` radians, pixels per metre; offset ``(B, 2)`` pixels.
        sigma: inlier noise, pixels.
        pitch, roll: camera tilt, radians; tilt: ``(3, 3)`` or ``(B, 3, 3)`` used instead.

    Returns:
        :class:`ExactPosterior`.
    """
    return component_posteriors(st, image_terms(pt, st, y, w, theta, scale, offset, pitch, roll, tilt), comps, sigma)


def exact_point_variance(st: SubspaceTensors, chol: torch.Tensor) -> torch.Tensor:
    """Posterior variance per point, ``(B, P)`` m^2 (trace of its 3x3 covariance over 3).

    Args:
        chol: ``(B, d, d)`` Cholesky factors of the posterior precision (of the chosen component).
    """
    P, _, d = st.E.shape
    if P * d * (d + 1) // 2 <= _GRAM_ENTRIES:  # one product with the covariances' triangles
        i, j, gram = st.point_gram()
        return torch.cholesky_inverse(chol)[:, i, j] @ gram.T / 3.0
    Et = st.E.reshape(3 * P, d).T.expand(chol.shape[0], d, 3 * P)
    Z = torch.linalg.solve_triangular(chol, Et, upper=False)                        # L^-1 E^T
    return (Z * Z).sum(1).reshape(-1, P, 3).mean(-1)


def chosen_point_variance(pt: PriorTensors, st: SubspaceTensors, comp: torch.Tensor, w: torch.Tensor,
                          theta: torch.Tensor, scale: torch.Tensor, offset: torch.Tensor, sigma: float,
                          pitch: float = 0.0, roll: float = 0.0, chunk: int = 32,
                          tilt: torch.Tensor | None = None) -> torch.Tensor:
    """Posterior variance per point, ``(B, P)`` m^2, of one component per batch element.

    Example:
        >>> import torch, motionprior as mp
        >>> from motionprior.reconstruct.posterior import PriorTensors
        >>> x = torch.randn(200, 660, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
        >>> prior = mp.SnippetPrior(mp.PriorConfig(num_components=2, rank=5, kmeans_restarts=1)).fit(x)
        >>> pt = PriorTensors.from_prior(prior); st = SubspaceTensors.from_tensors(pt, dim=40)
        >>> w = torch.ones(3, 220, dtype=torch.float64); one = torch.ones(3, dtype=torch.float64)
        >>> chosen_point_variance(pt, st, torch.tensor([0, 1, 0]), w, one, 100 * one, torch.zeros(3, 2), 2.0).shape
        torch.Size([3, 220])

    Args:
        comp: ``(B,)`` component; w: ``(B, P)`` inlier weights; theta, scale ``(B,)``; offset
            ``(B, 2)``: the camera and weights of the exact E-step that chose ``comp``.
    """
    y = torch.zeros(*w.shape, 2, dtype=pt.means.dtype)  # the covariance does not depend on y
    part = lambda c: None if tilt is None or tilt.dim() == 2 else tilt[c]
    return torch.cat([exact_point_variance(st, exact_posteriors(
        pt, st, comp[c, None], y[c], w[c], theta[c], scale[c], offset[c], sigma, pitch, roll,
        tilt if part(c) is None else part(c)).chol[:, 0])
        for c in chunks(comp.shape[0], chunk)])
