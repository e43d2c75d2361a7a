"""Restoring the image detail of a lift as far as the input's measured noise allows."""

import math

import torch

from motionprior.reconstruct.image_detail import input_noise_level, restore_image_detail


def _smooth_truth(T=120, seed=0):
    g = torch.Generator().manual_seed(seed)
    t = torch.arange(T, dtype=torch.float64)[:, None, None]
    base = torch.randn(20, 3, dtype=torch.float64, generator=g)
    phase = torch.rand(20, 3, dtype=torch.float64, generator=g) * 6.28
    return base + 0.2 * torch.sin(t / 8.0 + phase)


def test_noise_level_measures_white_noise_and_ignores_smooth_motion():
    truth = _smooth_truth()
    clean = 150.0 * truth[..., :2]
    seen = torch.ones(truth.shape[:2], dtype=torch.bool)
    assert input_noise_level(clean, seen) < 0.3
    g = torch.Generator().manual_seed(3)
    for sigma in (1.0, 2.0, 4.0):
        noisy = clean + sigma * torch.randn(clean.shape, dtype=torch.float64, generator=g)
        assert abs(input_noise_level(noisy, seen) - sigma) < 0.15 * sigma


def test_noise_level_skips_unseen_points_and_is_infinite_without_triples():
    truth = _smooth_truth()
    pts = 150.0 * truth[..., :2]
    seen = torch.ones(truth.shape[:2], dtype=torch.bool)
    seen[::3] = False                      # garbage where unseen changes nothing
    garbage = pts.clone()
    garbage[~seen] = 1e6
    assert input_noise_level(garbage, seen) == input_noise_level(pts, seen)
    alternate = torch.zeros_like(seen)
    alternate[::2] = True
    assert math.isinf(input_noise_level(pts, alternate))


def test_clean_input_gets_its_detail_back_and_depth_is_untouched():
    truth = _smooth_truth()
    T = truth.shape[0]
    s = 150.0
    pts = s * truth[..., :2] + 300.0
    g = torch.Generator().manual_seed(5)
    # a lift whose x, y miss slow and fast detail that differs between points
    lifted = truth.clone()
    lifted[..., :2] += 0.02 * torch.sin(torch.arange(T, dtype=torch.float64)[:, None, None] / 6.0
                                        + torch.arange(20.0, dtype=torch.float64)[:, None])
    lifted[..., :2] += 0.005 * torch.randn(T, 20, 2, dtype=torch.float64, generator=g)
    seen = torch.ones(T, 20, dtype=torch.bool)
    out, gains = restore_image_detail(lifted, pts, seen, seen.double(), s)
    before = (lifted[..., :2] - truth[..., :2]).norm(dim=-1).mean()
    after = (out[..., :2] - truth[..., :2]).norm(dim=-1).mean()
    assert gains.slow > 0.9 and gains.fast > 0.8
    assert after < 0.2 * before
    assert torch.equal(out[..., 2], lifted[..., 2])


def test_noisy_input_keeps_the_lift_smooth():
    truth = _smooth_truth()
    T = truth.shape[0]
    s = 150.0
    g = torch.Generator().manual_seed(6)
    pts = s * truth[..., :2] + 2.0 * torch.randn(T, 20, 2, dtype=torch.float64, generator=g)
    seen = torch.ones(T, 20, dtype=torch.bool)
    out, gains = restore_image_detail(truth.clone(), pts, seen, seen.double(), s)
    assert gains.fast < 0.1 and gains.slow < 0.3   # the residual is all noise
    acc = lambda x: (x[2:] - 2 * x[1:-1] + x[:-2]).norm(dim=-1).mean()
    noisy_lift = truth.clone()
    noisy_lift[..., :2] = pts / s
    assert acc(out) < 0.3 * acc(noisy_lift)


def test_outliers_and_unseen_points_get_no_fast_detail():
    truth = _smooth_truth()
    T = truth.shape[0]
    s = 150.0
    pts = s * truth[..., :2]
    pts[50, 7] += 80.0                                   # an outlier the lift rejected
    seen = torch.ones(T, 20, dtype=torch.bool)
    seen[60:70, 3] = False
    inlier = seen.double()
    inlier[50, 7] = 0.01
    lifted = truth.clone()
    out, _ = restore_image_detail(lifted, pts, seen, inlier, s)
    assert (out[50, 7, :2] - truth[50, 7, :2]).norm() < 0.01     # metres: the outlier is not followed
    assert (out[60:70, 3] - truth[60:70, 3]).norm(dim=-1).max() < 1e-3
