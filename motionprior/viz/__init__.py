"""Figures: stick figures of snippets, spectra, cluster sizes (matplotlib, no display needed)."""

from .stick import cluster_sizes_figure, snippet_grid_figure, spectrum_figure

__all__ = ["cluster_sizes_figure", "snippet_grid_figure", "spectrum_figure"]
