"""Stick-figure plots of snippets and plots of the prior's statistics."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..skeleton import BONES, JOINT_NAMES


def _figure(rows: int, cols: int, size: tuple[float, float]):
    from matplotlib.figure import Figure  # no pyplot: no global figure state, no display

    fig = Figure(figsize=size, dpi=80)
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def _draw_view(ax, joints: np.ndarray, hor: int, title: str | None) -> None:
    """Draw the ``(L, J, 3)`` frames of a snippet in one 2D view, colours running over time."""
    from matplotlib.collections import LineCollection

    L = joints.shape[0]
    child, parent = np.array(BONES).T
    right = np.array([JOINT_NAMES[c].startswith("r_") for c in child])
    segs = np.stack([joints[:, child][..., [hor, 1]], joints[:, parent][..., [hor, 1]]], axis=2)  # (L, B, 2, 2)
    t = np.repeat(np.linspace(0.0, 1.0, L), len(child))
    colours = np.stack([t, np.full_like(t, 0.2), 1.0 - t], axis=1)
    styles = np.tile(np.where(right, "dashed", "solid"), L)
    flat = segs.reshape(-1, 2, 2)
    for style in ("solid", "dashed"):
        keep = styles == style
        ax.add_collection(LineCollection(flat[keep], colors=colours[keep], linewidths=0.8, linestyles=style))
    fit_axes(ax, flat.reshape(-1, 2), 0.05, title, 7)


def fit_axes(ax, pts: np.ndarray, pad: float, title: str | None, fontsize: float) -> None:
    """Equal-aspect limits around ``pts (N, 2)`` (metres) plus ``pad``, no ticks, a small title."""
    if len(pts):
        ax.set_xlim(pts[:, 0].min() - pad, pts[:, 0].max() + pad)
        ax.set_ylim(pts[:, 1].min() - pad, pts[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=fontsize)


def snippet_grid_figure(snippets: np.ndarray, titles: Sequence[str] | None = None, cols: int = 4):
    """Stick figures of snippets, front (x-y) and side (z-y) view each.

    Args:
        snippets: ``(N, L, J, 3)`` metres, canonical frame.
        titles: ``N`` captions.

    Returns:
        a matplotlib ``Figure`` (left side solid, right side dashed; blue = first frame,
        red = last).
    """
    snippets = np.asarray(snippets)
    n = snippets.shape[0]
    cols = min(cols, n)
    rows = (n + cols - 1) // cols
    fig, axes = _figure(rows, 2 * cols, (2.4 * cols, 2.2 * rows))
    for ax in axes.flat:
        ax.axis("off")
    for i in range(n):
        r, c = divmod(i, cols)
        for v, hor in enumerate((0, 2)):
            ax = axes[r, 2 * c + v]
            ax.axis("on")
            caption = None
            if v == 0 and titles is not None:
                caption = titles[i]
            _draw_view(ax, snippets[i], hor, caption)
    fig.tight_layout()
    return fig


def spectrum_figure(singular_values: np.ndarray, counts: np.ndarray, unit: str = "m²"):
    """Per-component variance spectra ``S^2 / n_j`` (log scale), ``(K, r)`` and ``(K,)``;
    ``unit`` labels the axis ("whitened" when the prior lives in whitened coordinates)."""
    fig, axes = _figure(1, 1, (5, 3.5))
    ax = axes[0, 0]
    sv = np.asarray(singular_values, np.float64)
    counts = np.maximum(np.asarray(counts, np.float64), 1)
    for j in range(sv.shape[0]):
        var = sv[j] ** 2 / counts[j]
        var = var[var > 0]
        ax.semilogy(np.arange(1, var.size + 1), var, lw=0.8)
    ax.set_xlabel("component direction")
    ax.set_ylabel(f"variance ({unit})")
    ax.set_title("singular-value spectra per component")
    fig.tight_layout()
    return fig


def cluster_sizes_figure(counts: np.ndarray):
    """Bar chart of snippets per component, ``(K,)``."""
    fig, axes = _figure(1, 1, (5, 3))
    ax = axes[0, 0]
    counts = np.asarray(counts)
    ax.bar(np.arange(counts.size), counts)
    ax.set_xlabel("component")
    ax.set_ylabel("snippets")
    ax.set_title("cluster sizes")
    fig.tight_layout()
    return fig
