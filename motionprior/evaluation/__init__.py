"""Evaluation protocols for lifting, each with its cases and its scores.

* :mod:`~motionprior.evaluation.orthographic`: held-out motions rendered by the paper's
  orthographic camera at a random yaw, scale and offset, in five variants (clean, noise,
  missing runs, outliers, all three);
* :mod:`~motionprior.evaluation.real_camera`: held-out motions seen by a random static pinhole
  camera as a phone or a tripod sees a person (tilt, height, focal length, distance), with a
  detector's errors, and a variant with its left/right label swaps.
"""

from .orthographic import VARIANTS, Case, Scores, markdown_table, missing_runs, render_case, score

__all__ = ["Case", "Scores", "VARIANTS", "markdown_table", "missing_runs", "render_case", "score"]
