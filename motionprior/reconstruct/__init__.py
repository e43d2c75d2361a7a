"""Bayesian 3D reconstruction from 2D points: per-snippet MAP under the prior, stitched."""

from .api import reconstruct, window_starts
from .config import ReconstructConfig
from .result import Reconstruction

__all__ = ["Reconstruction", "ReconstructConfig", "reconstruct", "window_starts"]
