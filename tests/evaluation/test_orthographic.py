import numpy as np
import pytest
import torch

from motionprior import MotionPriorError
from motionprior.evaluation import VARIANTS, missing_runs, render_case
from motionprior.synth import generate_motion


def test_variants_corrupt_as_named():
    m = generate_motion("walk", rng=np.random.default_rng(0), num_frames=90)
    clean = render_case(m, "a_clean", np.random.default_rng(1))
    assert torch.isfinite(clean.points2d).all() and not clean.outliers.any()
    miss = render_case(m, "c_missing20", np.random.default_rng(1))
    share = float(torch.isnan(miss.points2d[..., 0]).double().mean())
    assert 0.17 < share < 0.23
    out = render_case(m, "d_outliers5", np.random.default_rng(1))
    assert 0.02 < float(out.outliers.double().mean()) < 0.08
    noisy = render_case(m, "b_noise2px", np.random.default_rng(1))
    d = (noisy.points2d - clean.points2d).norm(dim=-1)
    assert 1.5 < float(d.mean()) < 3.5   # Rayleigh mean of 2 px per axis is 2.5 px
    every = render_case(m, "e_all", np.random.default_rng(1))
    assert torch.isnan(every.points2d).any() and every.outliers.any()
    assert set(VARIANTS) == {"a_clean", "b_noise2px", "c_missing20", "d_outliers5", "e_all"}


def test_truth_matches_the_render():
    m = generate_motion("run", rng=np.random.default_rng(2), num_frames=30)
    c = render_case(m, "a_clean", np.random.default_rng(3))
    recon = c.scale * c.truth[..., :2] + c.offset
    torch.testing.assert_close(recon, c.points2d)


def test_missing_runs_are_runs_and_bad_variant():
    mask = missing_runs(200, 20, 0.2, np.random.default_rng(0))
    assert 0.19 < mask.mean() < 0.23
    starts = (mask[1:] & ~mask[:-1]).sum()
    assert starts < mask.sum() / 3  # mostly runs, not single frames
    m = generate_motion("idle", rng=np.random.default_rng(0), num_frames=20)
    with pytest.raises(MotionPriorError, match="unknown variant"):
        render_case(m, "z_nope", np.random.default_rng(0))
