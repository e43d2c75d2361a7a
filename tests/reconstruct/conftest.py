"""Fixtures shared by the reconstruction tests."""

import pytest

from motionprior import PriorConfig, SnippetLayout, SnippetPrior, snippets_from_motions
from motionprior.datasets import split_by_subject
from motionprior.synth import generate_dataset


@pytest.fixture(scope="session")
def synth():
    """``(prior, training snippets, split)``: a small prior (K = 8, rank 20) on synthetic motion,
    a quarter of the subjects held out."""
    motions = generate_dataset(num_subjects=8, motions_per_subject=5, num_frames=90, seed=1)
    split = split_by_subject(motions, val_fraction=0.25)
    x = snippets_from_motions(split.train, 11, 2, mirror=True)
    prior = SnippetPrior(PriorConfig(num_components=8, rank=20, kmeans_restarts=1), SnippetLayout()).fit(x)
    return prior, x, split


@pytest.fixture(scope="session")
def synth_prior(synth):
    return synth[0]
