"""A prior fit on generated motions prefers held-out generated motions to shuffled frames."""

import numpy as np

from motionprior import Motion, PriorConfig, SnippetLayout, SnippetPrior, snippets_from_motions
from motionprior.datasets import split_by_subject
from motionprior.synth import generate_dataset


def test_held_out_motion_scores_far_above_shuffled_frames():
    motions = generate_dataset(num_subjects=8, motions_per_subject=6, num_frames=120, seed=3)
    split = split_by_subject(motions, val_fraction=0.25)
    x_train = snippets_from_motions(split.train, 11, 2, mirror=True)
    prior = SnippetPrior(PriorConfig(num_components=8, rank=20), SnippetLayout()).fit(x_train)
    x_val = snippets_from_motions(split.val, 11, 2)
    rng = np.random.default_rng(0)
    shuffled = [Motion(m.joints[rng.permutation(m.num_frames)], fps=m.fps) for m in split.val]
    x_shuf = snippets_from_motions(shuffled, 11, 2)
    ll_val, ll_shuf = prior.log_prob(x_val), prior.log_prob(x_shuf)
    assert float(ll_val.mean() - ll_shuf.mean()) > 500.0  # nats per snippet
    assert float((ll_val > ll_shuf.median()).float().mean()) > 0.95
