"""``SnippetPrior``: the Gaussian-mixture prior over snippet vectors (paper eq. 1).

The statistics live in whitened coordinates ``w = x @ W.T``, where ``W = G^(-1/2)`` for the
covariance ``G`` of all training snippets (its eigenvalues floored at ``var_floor``); with
``whiten=False``, ``W = I`` and this is exactly the paper's model. In ``w`` each component ``j``
is a Gaussian with mean ``m_j`` and a low-rank-plus-isotropic covariance

    C_j = U_j diag(lambda_j) U_j^T + sigma_j^2 (I - U_j U_j^T),

where ``U_j`` ``(D, r)`` are the top ``r`` right singular vectors of the cluster's centred data,
``lambda_j = S_j^2 / n_j`` (the paper's ``Lambda_j = U S^2 U^T / n_j``) and ``sigma_j^2`` is the mean
discarded variance, floored so that the density is proper. In snippet space the covariance is
``W^-1 C_j W^-T``: the variance the rank-r basis leaves out keeps the shape of the data's own
covariance instead of being spread evenly over all 660 coordinates, which raises the held-out
likelihood a lot (see benchmarks/fit_prior.py). A cluster with fewer than ``r + 1`` members pads
``U_j`` with zero columns whose ``lambda`` equals ``sigma_j^2``; the formulas stay exact.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from torch import nn

from ..atomic import atomic_write
from ..errors import CheckpointError, MotionPriorError
from ..skeleton import JOINT_NAMES, PARENTS
from ..snippets import SnippetLayout

FORMAT = "motionprior.SnippetPrior"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class PriorConfig:
    """Hyperparameters of :class:`SnippetPrior` and its fit.

    Attributes:
        num_components: mixture components ``K`` (the paper's ``m``).
        rank: singular vectors kept per component ``r`` (the paper keeps 50).
        var_floor: smallest variance, m^2: of any direction of the whitening covariance, or of
            any component when ``whiten`` is off.
        whiten: model the components in coordinates whitened by the training covariance.
        points_per_direction: a cluster of ``n_j`` snippets keeps at most
            ``n_j / points_per_direction`` of its ``rank`` directions (0 = always ``rank``, the
            paper). A small cluster's minor directions fit noise that held-out data pays for: on
            5,000 CMU snippets at K = 32 the held-out log-likelihood per dimension rises from
            1.75 (no cap) to 3.69 (40), and on all 97k from 3.73 to 3.77.
        kmeans_restarts: k-means runs with different seeds; the lowest inertia wins.
        kmeans_iters: Lloyd iterations per run.
        em_iters: iterations of exact mixture-of-PPCA EM after k-means/SVD (0 = the paper).
        em_prune: responsibilities below this are dropped in the EM M-step, for speed.
        seed: seed of the fit's own random generator.
    """

    num_components: int = 32
    rank: int = 50
    var_floor: float = 1e-6
    whiten: bool = True
    points_per_direction: float = 40.0
    kmeans_restarts: int = 3
    kmeans_iters: int = 100
    em_iters: int = 0
    em_prune: float = 1e-4
    seed: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.num_components, int) and self.num_components >= 1):
            raise MotionPriorError(f"num_components must be a positive int; got {self.num_components!r}")
        if not (isinstance(self.rank, int) and self.rank >= 0):
            raise MotionPriorError(f"rank must be a non-negative int; got {self.rank!r}")
        if not self.var_floor > 0:
            raise MotionPriorError(f"var_floor must be > 0 (m^2); got {self.var_floor!r}")
        if self.kmeans_restarts < 1 or self.kmeans_iters < 1 or self.em_iters < 0:
            raise MotionPriorError("kmeans_restarts and kmeans_iters must be >= 1 and em_iters >= 0")


class SnippetPrior(nn.Module):
    """Mixture of low-rank Gaussians over snippet vectors ``(B, D)``.

    All statistics are buffers, so ``.to(device)``, ``state_dict()`` and ``torch.save`` work;
    :meth:`save` / :meth:`load` add the config, skeleton, layout and a format version.

    Args:
        config: :class:`PriorConfig` (``num_components`` and ``rank`` size the buffers).
        layout: the snippet layout (length, fps, joint names) the prior models.

    Buffers (float64 unless converted), in whitened coordinates: ``means (K, D)``,
    ``bases (K, D, r)``, ``variances (K, r)``, ``noise_var (K,)``; and ``log_weights (K,)``,
    ``counts (K,)``, ``whitener (D, D)`` ``W``, ``unwhitener (D, D)`` ``W^-1``,
    ``log_det_whitener ()`` ``log|det W|``, ``var_floor ()`` (the floor in whitened units).

    Example:
        >>> import torch
        >>> from motionprior import SnippetPrior, PriorConfig, SnippetLayout
        >>> g = torch.Generator().manual_seed(0)
        >>> x = torch.randn(400, 12, generator=g)
        >>> prior = SnippetPrior(PriorConfig(num_components=2, rank=3), SnippetLayout(1, 30.0, ("a", "b", "c", "d")))
        >>> prior = prior.fit(x)
        >>> prior.log_prob(x[:5]).shape
        torch.Size([5])
    """

    def __init__(self, config: PriorConfig | None = None, layout: SnippetLayout | None = None):
        super().__init__()
        self.config = config or PriorConfig()
        self.layout = layout or SnippetLayout()
        K, D, r = self.config.num_components, self.layout.dim, min(self.config.rank, self.layout.dim)
        # float64 by default: the density assumes orthonormal bases, which float32 rounds off
        f64 = {"dtype": torch.float64}
        self.register_buffer("means", torch.zeros(K, D, **f64))
        self.register_buffer("bases", torch.zeros(K, D, r, **f64))
        self.register_buffer("variances", torch.full((K, r), self.config.var_floor, **f64))
        self.register_buffer("noise_var", torch.full((K,), self.config.var_floor, **f64))
        self.register_buffer("log_weights", torch.full((K,), -math.log(K), **f64))
        self.register_buffer("var_floor", torch.tensor(self.config.var_floor, **f64))
        self.register_buffer("counts", torch.zeros(K, **f64))
        self.register_buffer("whitener", torch.eye(D, **f64))
        self.register_buffer("unwhitener", torch.eye(D, **f64))
        self.register_buffer("log_det_whitener", torch.zeros((), **f64))
        self.fit_report_ = None

    # ----------------------------------------------------------------- sizes
    @property
    def num_components(self) -> int:
        return self.means.shape[0]

    @property
    def dim(self) -> int:
        return self.means.shape[1]

    @property
    def rank(self) -> int:
        return self.bases.shape[2]

    @property
    def weights(self) -> torch.Tensor:
        """``(K,)`` mixture weights pi_j."""
        return self.log_weights.exp()

    # ----------------------------------------------------------------- fitting
    def fit(self, x: torch.Tensor, *, progress=None, x_val: torch.Tensor | None = None) -> "SnippetPrior":
        """Fit by k-means, then a truncated SVD per cluster (and optional EM); returns ``self``.

        Args:
            x: ``(N, D)`` training snippets, metres.
            progress: optional callable ``progress(stage: str, step: int, total: int)``.
            x_val: optional ``(M, D)`` held-out snippets scored after every EM iteration.
        """
        from .fit import fit_mixture

        if x.dim() != 2 or x.shape[1] != self.dim:
            raise MotionPriorError(f"fit expects snippets (N, {self.dim}); got shape {tuple(x.shape)}")
        params, report = fit_mixture(x, self.config, progress=progress, x_val=x_val)
        self.set_parameters(**params)
        self.fit_report_ = report
        return self

    def set_parameters(self, *, means, bases, variances, noise_var, log_weights, counts,
                       whitener=None, unwhitener=None, var_floor=None) -> None:
        """Replace all statistics (shapes as the buffers, whitened coordinates)."""
        K, D, r = bases.shape
        if means.shape != (K, D) or variances.shape != (K, r) or noise_var.shape != (K,):
            raise MotionPriorError("set_parameters: inconsistent shapes")
        if (K, D, r) != tuple(self.bases.shape):
            raise MotionPriorError(f"parameters of shape (K, D, r)={(K, D, r)} do not fit this prior's "
                                   f"{tuple(self.bases.shape)}")
        dt = self.means.dtype
        if whitener is not None:
            self.whitener.copy_(whitener.to(dt))
            self.unwhitener.copy_(unwhitener.to(dt))
            sign, logdet = torch.linalg.slogdet(whitener.to(torch.float64))
            if sign <= 0:
                raise MotionPriorError("the whitener must have a positive determinant")
            self.log_det_whitener.copy_(logdet.to(dt))
        if var_floor is not None:
            self.var_floor.fill_(float(var_floor))
        floor = float(self.var_floor)
        self.means.copy_(means.to(dt))
        self.bases.copy_(bases.to(dt))
        self.noise_var.copy_(noise_var.clamp_min(floor).to(dt))
        self.variances.copy_(variances.clamp_min(floor).to(dt))
        self.log_weights.copy_(log_weights.to(dt))
        self.counts.copy_(counts.to(dt))

    # ----------------------------------------------------------------- densities
    def _check_input(self, x: torch.Tensor) -> torch.Tensor:
        x = torch.as_tensor(x)
        if x.dim() != 2 or x.shape[1] != self.dim:
            raise MotionPriorError(f"expected snippets (B, {self.dim}); got shape {tuple(x.shape)}")
        return x

    def component_log_prob(self, x: torch.Tensor, chunk: int = 4096) -> torch.Tensor:
        """Log-density of every component, without weights: ``(B, D) -> (B, K)``.

        Computed in float64 for the residual outside each component's subspace.
        """
        x = self._check_input(x)
        f64 = torch.float64
        W = self.whitener.to(f64)
        mu, U = self.means.to(f64), self.bases.to(f64)
        lam, s2 = self.variances.to(f64), self.noise_var.to(f64)
        D, r = self.dim, self.rank
        mu_sq = (mu * mu).sum(1)                          # (K,)
        muU = torch.einsum("kd,kdr->kr", mu, U)          # (K, r)
        logdet = lam.log().sum(1) + (D - r) * s2.log() - 2.0 * self.log_det_whitener.to(f64)  # (K,)
        U_flat = U.permute(1, 0, 2).reshape(D, -1)       # (D, K*r)
        out = []
        for s in range(0, x.shape[0], chunk):
            xb = x[s : s + chunk].to(f64) @ W.T
            z = (xb @ U_flat).reshape(xb.shape[0], -1, r) - muU        # (B, K, r)
            d2 = ((xb * xb).sum(1, keepdim=True) - 2.0 * xb @ mu.T + mu_sq).clamp_min(0)
            resid = (d2 - (z * z).sum(-1)).clamp_min(0)
            maha = (z * z / lam).sum(-1) + resid / s2
            out.append(-0.5 * (D * math.log(2 * math.pi) + logdet + maha))
        return torch.cat(out).to(x.dtype if x.is_floating_point() else f64)

    def joint_log_prob(self, x: torch.Tensor) -> torch.Tensor:
        """``log pi_j + log N_j(x)``: ``(B, D) -> (B, K)``."""
        lp = self.component_log_prob(x)
        return lp + self.log_weights.to(lp.dtype)

    def log_prob(self, x: torch.Tensor) -> torch.Tensor:
        """Exactly normalised log-density of the mixture: ``(B, D) -> (B,)`` (nats)."""
        return torch.logsumexp(self.joint_log_prob(x), dim=1)

    score_samples = log_prob

    def score(self, x: torch.Tensor) -> float:
        """Mean log-likelihood per snippet (nats), as scikit-learn's ``score``."""
        return float(self.log_prob(x).mean())

    def responsibilities(self, x: torch.Tensor) -> torch.Tensor:
        """Posterior component probabilities ``(B, D) -> (B, K)``, rows summing to 1."""
        return torch.softmax(self.joint_log_prob(x), dim=1)

    predict_proba = responsibilities

    def predict(self, x: torch.Tensor) -> torch.Tensor:
        """Most probable component per snippet ``(B, D) -> (B,)``."""
        return self.joint_log_prob(x).argmax(1)

    def covariance(self, j: int) -> torch.Tensor:
        """Dense ``(D, D)`` covariance of component ``j`` in snippet space (float64, m^2)."""
        U = self.bases[j].to(torch.float64)
        lam, s2 = self.variances[j].to(torch.float64), self.noise_var[j].to(torch.float64)
        eye = torch.eye(self.dim, dtype=torch.float64, device=U.device)
        Wi = self.unwhitener.to(torch.float64)
        return Wi @ ((U * lam) @ U.T + s2 * (eye - U @ U.T)) @ Wi.T

    def mean_snippets(self) -> torch.Tensor:
        """``(K, D)`` component means in snippet space (metres)."""
        return self.means @ self.unwhitener.T

    def sample(self, n: int, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Draw ``n`` snippets: returns ``(x (n, D), component (n,))``."""
        comp = torch.multinomial(self.weights.cpu().double(), n, replacement=True, generator=generator)
        comp = comp.to(self.means.device)
        U = self.bases[comp]                                        # (n, D, r)
        a = torch.randn(n, self.rank, generator=generator).to(self.means) * self.variances[comp].sqrt()
        e = torch.randn(n, self.dim, generator=generator).to(self.means)
        e = e - torch.einsum("ndr,nr->nd", U, torch.einsum("ndr,nd->nr", U, e))
        w = self.means[comp] + torch.einsum("ndr,nr->nd", U, a) + e * self.noise_var[comp].sqrt()[:, None]
        return w @ self.unwhitener.T, comp

    # ----------------------------------------------------------------- checkpoints
    def checkpoint(self, meta: dict | None = None) -> dict:
        """The dict that :meth:`save` writes."""
        return {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "config": asdict(self.config),
            "layout": self.layout.to_dict(),
            "skeleton": {"joint_names": list(JOINT_NAMES), "parents": list(PARENTS)},
            "state_dict": {k: v.detach().cpu() for k, v in self.state_dict().items()},
            "meta": dict(meta or {}),
        }

    def save(self, path: str | os.PathLike, meta: dict | None = None) -> Path:
        """Write a checkpoint atomically (temp file, then rename)."""
        ckpt = self.checkpoint(meta)
        return atomic_write(path, lambda tmp: torch.save(ckpt, tmp))

    @classmethod
    def load(cls, path: str | os.PathLike, map_location: str | torch.device = "cpu") -> "SnippetPrior":
        """Load a checkpoint written by :meth:`save` (``strict=True``); clear errors otherwise."""
        path = Path(path)
        if not path.is_file():
            raise CheckpointError(f"{path}: no such checkpoint file")
        try:
            ckpt = torch.load(path, map_location=map_location, weights_only=True)
        except Exception as exc:  # torch raises many types for corrupt files
            raise CheckpointError(f"{path}: not a readable torch checkpoint ({type(exc).__name__}: {exc})") from exc
        return cls.from_checkpoint(ckpt, source=str(path))

    @classmethod
    def from_checkpoint(cls, ckpt: dict, source: str = "<checkpoint>") -> "SnippetPrior":
        if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
            raise CheckpointError(f"{source}: not a SnippetPrior checkpoint (format {ckpt.get('format') if isinstance(ckpt, dict) else type(ckpt).__name__!r}, expected {FORMAT!r})")
        if ckpt.get("version") != FORMAT_VERSION:
            raise CheckpointError(f"{source}: checkpoint format version {ckpt.get('version')!r}; this motionprior reads version {FORMAT_VERSION}")
        names = tuple(ckpt.get("skeleton", {}).get("joint_names", ()))
        if names != JOINT_NAMES:
            raise CheckpointError(f"{source}: checkpoint skeleton {names} differs from motionprior.JOINT_NAMES")
        try:
            config = PriorConfig(**ckpt["config"])
            layout = SnippetLayout.from_dict(ckpt["layout"])
        except (KeyError, TypeError, MotionPriorError) as exc:
            raise CheckpointError(f"{source}: bad config or layout in checkpoint: {exc}") from exc
        prior = cls(config, layout)
        try:
            prior.load_state_dict(ckpt["state_dict"], strict=True)
        except (KeyError, RuntimeError) as exc:
            raise CheckpointError(f"{source}: state does not match its config (K={config.num_components}, "
                                  f"rank={config.rank}, D={layout.dim}): {exc}") from exc
        prior.meta = dict(ckpt.get("meta", {}))
        return prior

    def extra_repr(self) -> str:
        return f"num_components={self.num_components}, dim={self.dim}, rank={self.rank}, fps={self.layout.fps}"
