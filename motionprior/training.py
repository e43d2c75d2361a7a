"""Training a :class:`SnippetPrior` on motions, with optional logging to a TensorBoard-like writer.

The library never opens a writer: pass one (anything with ``add_scalar``, ``add_histogram``,
``add_figure``, ``add_text``, e.g. ``torch.utils.tensorboard.SummaryWriter``).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import torch

from .datasets import DataSplit
from .errors import MotionPriorError
from .prior import FitReport, PriorConfig, SnippetPrior
from .snippets import SnippetLayout, snippet_joints, snippets_from_motions


class Writer(Protocol):
    def add_scalar(self, tag: str, value: float, global_step: int | None = None) -> None: ...
    def add_histogram(self, tag: str, values, global_step: int | None = None) -> None: ...
    def add_figure(self, tag: str, figure, global_step: int | None = None) -> None: ...
    def add_text(self, tag: str, text: str, global_step: int | None = None) -> None: ...


@dataclass(frozen=True)
class SnippetConfig:
    """How motions are cut for training: ``length`` frames, every ``stride``, mirrored or not."""

    length: int = 11
    stride: int = 1
    mirror: bool = True


@dataclass
class TrainResult:
    """A trained prior and how well it fits.

    Attributes:
        prior: the fitted :class:`SnippetPrior`.
        report: k-means/SVD/EM details.
        num_train, num_val: snippets used.
        train_log_likelihood, val_log_likelihood: mean per snippet (nats); ``nan`` without val.
        seconds: wall time of the fit.
    """

    prior: SnippetPrior
    report: FitReport
    num_train: int
    num_val: int
    train_log_likelihood: float
    val_log_likelihood: float
    seconds: float

    @property
    def val_log_likelihood_per_dim(self) -> float:
        return self.val_log_likelihood / self.prior.dim

    @property
    def train_log_likelihood_per_dim(self) -> float:
        return self.train_log_likelihood / self.prior.dim

    def summary(self) -> str:
        p = self.prior
        lines = [
            f"prior: K={p.num_components} components, rank {p.rank}, D={p.dim} "
            f"({p.layout.length} frames x {len(p.layout.joint_names)} points x 3 at {p.layout.fps:g} fps)",
            f"snippets: {self.num_train} train, {self.num_val} validation",
            f"log-likelihood per snippet: train {self.train_log_likelihood:.1f}, "
            f"validation {self.val_log_likelihood:.1f} nats "
            f"({self.train_log_likelihood_per_dim:.3f} / {self.val_log_likelihood_per_dim:.3f} per dim)",
            f"cluster sizes: min {min(self.report.cluster_sizes)}, median "
            f"{int(np.median(self.report.cluster_sizes))}, max {max(self.report.cluster_sizes)}",
            "fit seconds: " + ", ".join(f"{k} {v:.1f}" for k, v in self.report.seconds.items()),
        ]
        return "\n".join(lines)


def _bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="fit prior", unit="step", file=sys.stderr)


def train_prior(
    split: DataSplit,
    config: PriorConfig,
    snippets: SnippetConfig = SnippetConfig(),
    *,
    writer: Writer | None = None,
    progress: bool = True,
    num_samples: int = 8,
    max_figure_components: int = 16,
) -> TrainResult:
    """Cut snippets from ``split``, fit the prior, score train and validation, and log.

    Args:
        split: training and validation motions (all at the same fps).
        config: the prior's hyperparameters.
        snippets: snippet length, stride and mirror augmentation.
        writer: optional TensorBoard-like writer (see :class:`Writer`).
        progress: show a progress bar on stderr.
        num_samples: snippets drawn from the prior for the samples figure.

    Returns:
        :class:`TrainResult`.
    """
    fps = {m.fps for m in split.train + split.val}
    if len(fps) != 1:
        raise MotionPriorError(f"all motions must share one frame rate to train a prior; got {sorted(fps)}")
    layout = SnippetLayout(length=snippets.length, fps=fps.pop())
    stages = 4 + config.em_iters
    bar = _bar(stages, progress)

    def step(stage: str, *_):
        if bar is not None:
            bar.set_postfix_str(stage)
            bar.update(1)

    x_train = snippets_from_motions(split.train, snippets.length, snippets.stride, mirror=snippets.mirror)
    x_val = snippets_from_motions(split.val, snippets.length, snippets.stride, mirror=False)
    step("snippets")
    if x_train.shape[0] < config.num_components:
        raise MotionPriorError(f"{x_train.shape[0]} training snippets are too few for "
                               f"{config.num_components} components")
    t0 = time.perf_counter()
    prior = SnippetPrior(config, layout).fit(x_train, progress=lambda s, i, n: step(s) if s == "em" else None,
                                              x_val=x_val if len(x_val) else None)
    seconds = time.perf_counter() - t0
    step("fit")
    train_ll = prior.score(x_train)
    val_ll = prior.score(x_val) if len(x_val) else float("nan")
    step("score")
    result = TrainResult(prior, prior.fit_report_, int(x_train.shape[0]), int(x_val.shape[0]),
                         train_ll, val_ll, seconds)
    if writer is not None:
        log_training(writer, result, x_train, x_val, num_samples, max_figure_components)
    step("log")
    if bar is not None:
        bar.close()
    return result


def log_training(writer: Writer, result: TrainResult, x_train: torch.Tensor, x_val: torch.Tensor,
                 num_samples: int = 8, max_figure_components: int = 16) -> None:
    """Write the scalars, histograms and figures of a training run to ``writer``."""
    from .viz import cluster_sizes_figure, snippet_grid_figure, spectrum_figure

    prior, report = result.prior, result.report
    D = prior.dim
    for i, ll in enumerate(report.em_log_likelihood):
        writer.add_scalar("em/train_log_likelihood_per_snippet", ll, i)
    for i, ll in enumerate(report.em_val_log_likelihood):
        writer.add_scalar("em/val_log_likelihood_per_snippet", ll, i)
    writer.add_scalar("log_likelihood/train_per_snippet", result.train_log_likelihood, 0)
    writer.add_scalar("log_likelihood/train_per_dim", result.train_log_likelihood / D, 0)
    if result.num_val:
        writer.add_scalar("log_likelihood/val_per_snippet", result.val_log_likelihood, 0)
        writer.add_scalar("log_likelihood/val_per_dim", result.val_log_likelihood / D, 0)
        writer.add_histogram("log_likelihood/val_snippets", prior.log_prob(x_val).float(), 0)
    writer.add_histogram("log_likelihood/train_snippets", prior.log_prob(x_train[:: max(1, len(x_train) // 20000)]).float(), 0)
    counts = np.asarray(report.cluster_sizes)
    writer.add_histogram("clusters/sizes", torch.as_tensor(counts, dtype=torch.float32), 0)
    for j, n in enumerate(counts):
        writer.add_scalar("clusters/size", float(n), j)
    writer.add_figure("clusters/sizes", cluster_sizes_figure(counts), 0)
    unit = "whitened units" if prior.config.whiten else "m²"
    writer.add_figure("spectra/singular_values", spectrum_figure(report.singular_values.numpy(), counts, unit), 0)
    order = np.argsort(-counts)[:max_figure_components]
    means = snippet_joints(prior.mean_snippets()[torch.as_tensor(order)].float(), prior.layout.length).numpy()
    writer.add_figure("components/mean_snippets",
                      snippet_grid_figure(means, [f"#{j} n={counts[j]}" for j in order]), 0)
    gen = torch.Generator().manual_seed(0)
    samples, comp = prior.sample(num_samples, generator=gen)
    writer.add_figure("samples/prior",
                      snippet_grid_figure(snippet_joints(samples.float(), prior.layout.length).numpy(),
                                          [f"from #{int(c)}" for c in comp]), 0)
    writer.add_text("summary", "    " + result.summary().replace("\n", "\n    "), 0)
