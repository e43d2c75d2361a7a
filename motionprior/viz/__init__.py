"""Figures: stick figures of snippets, spectra, cluster sizes (matplotlib, no display needed)."""

from .skeleton3d import draw_skeleton_3d, project_view, save_figure, summary_figure, turntable_video
from .stick import cluster_sizes_figure, snippet_grid_figure, spectrum_figure

__all__ = ["cluster_sizes_figure", "draw_skeleton_3d", "project_view", "save_figure", "snippet_grid_figure",
           "spectrum_figure", "summary_figure", "turntable_video"]
