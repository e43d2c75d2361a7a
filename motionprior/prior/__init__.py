"""The Gaussian-mixture snippet prior and its k-means/SVD (and EM) fit."""

from .fit import FitReport, fit_mixture, weighted_pca
from .kmeans import KMeansResult, kmeans, kmeans_plusplus
from .mixture import FORMAT_VERSION, PriorConfig, SnippetPrior

__all__ = ["FORMAT_VERSION", "FitReport", "KMeansResult", "PriorConfig", "SnippetPrior",
           "fit_mixture", "kmeans", "kmeans_plusplus", "weighted_pca"]
