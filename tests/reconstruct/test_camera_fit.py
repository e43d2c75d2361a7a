import math

import pytest
import torch

from motionprior.camera import project
from motionprior.reconstruct.camera_fit import fit_scale_offset, refine_yaw


@pytest.mark.parametrize("pitch,roll", [(0.0, 0.0), (0.3, -0.1)])
def test_refine_yaw_matches_a_brute_force_grid(pitch, roll):
    g = torch.Generator().manual_seed(0)
    B, P = 5, 30
    x = torch.randn(B, P, 3, generator=g, dtype=torch.float64)
    true = torch.rand(B, generator=g, dtype=torch.float64) * 2 * math.pi
    y = project(x, true, torch.full((B,), 120.0, dtype=torch.float64),
                torch.tensor([300.0, 200.0], dtype=torch.float64).expand(B, 2), pitch, roll)
    y = y + torch.randn(y.shape, generator=g, dtype=torch.float64)
    w = torch.rand(B, P, generator=g, dtype=torch.float64)
    start = true + 0.3
    th, s, v = refine_yaw(x, y, w, start, 0.5, steps=41, pitch=pitch, roll=roll)
    # brute force: every grid yaw, its least-squares scale and offset, the weighted error
    cand = start[:, None] + torch.linspace(-0.5, 0.5, 41, dtype=torch.float64)[None]
    q = project(x[:, None], cand, torch.ones_like(cand), torch.zeros(B, 41, 2, dtype=torch.float64), pitch, roll)
    sb, vb = fit_scale_offset(q, y[:, None], w[:, None])
    err = (w[:, None] * ((y[:, None] - (sb[..., None, None] * q + vb[:, :, None])) ** 2).sum(-1)).sum(-1)
    best = err.argmin(1)
    ar = torch.arange(B)
    torch.testing.assert_close(th, cand[ar, best])
    torch.testing.assert_close(s, sb[ar, best])
    torch.testing.assert_close(v, vb[ar, best])
    assert (th - true).abs().max() < 0.03  # the grid step is 0.025 rad
