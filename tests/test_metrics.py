import math

import pytest
import torch

from motionprior import metrics
from motionprior.skeleton import JOINT_INDEX


def _seq(seed=0, T=12):
    return torch.randn(T, 20, 3, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return torch.tensor([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=torch.float64)


def test_alignments_remove_what_they_should():
    true = _seq()
    moved = 1.7 * true @ _rot_y(0.8).T + torch.tensor([1.0, -2.0, 0.5], dtype=torch.float64)
    assert float(metrics.p_mpjpe(moved, true)) < 1e-9
    assert float(metrics.rigid_sequence_error(moved, true)) < 1e-9
    assert float(metrics.mpjpe(moved, true)) > 0.1
    shifted = true + torch.tensor([3.0, 0.0, 0.0], dtype=torch.float64)
    assert float(metrics.mpjpe(shifted, true)) < 1e-12
    assert float(metrics.n_mpjpe(2.0 * true, true)) < 1e-9


def test_procrustes_refuses_reflections():
    true = _seq(1)
    mirrored = true * torch.tensor([-1.0, 1.0, 1.0], dtype=torch.float64)
    assert float(metrics.p_mpjpe(mirrored, true)) > 0.1


def test_per_frame_rigid_differs_from_sequence_rigid():
    true = _seq(2)
    spun = torch.stack([f @ _rot_y(0.3 * t).T for t, f in enumerate(true)])
    assert float(metrics.p_mpjpe(spun, true)) < 1e-9
    assert float(metrics.rigid_sequence_error(spun, true)) > 0.05


def test_acceleration_bones_skating_and_flips():
    true = _seq(3, T=30)
    assert float(metrics.acceleration_error(true, true, 30.0)) == 0.0
    noisy = true + 0.01 * _seq(4, T=30)
    assert float(metrics.acceleration_error(noisy, true, 30.0)) > 0.0
    assert float(metrics.bone_length_std(true[:1].expand(30, 20, 3))) < 1e-12
    j = torch.zeros(10, 20, 3, dtype=torch.float64)
    j[:, JOINT_INDEX["l_ankle"], 0] = torch.arange(10, dtype=torch.float64) * 0.01  # 0.3 m/s at 30 fps
    j[:, JOINT_INDEX["l_toe"], 0] = torch.arange(10, dtype=torch.float64) * 0.01
    contacts = torch.zeros(10, 2, dtype=torch.bool)
    contacts[:, 0] = True
    assert abs(float(metrics.foot_skating(j, contacts, 30.0)) - 0.3) < 1e-9
    flipped = noisy.clone()
    flipped[5] = flipped[5] * torch.tensor([1.0, 1.0, -1.0], dtype=torch.float64)  # a depth flip
    assert float(metrics.flip_share(noisy, true)) < 0.2  # noise alone: only a few frames over 2x median
    assert float(metrics.flip_share(flipped, true)) > float(metrics.flip_share(noisy, true))
    per_frame = metrics.p_mpjpe_per_frame(flipped, true)
    assert int(per_frame.argmax()) == 5 and per_frame[5] > 2 * per_frame.median()


def test_uncertainty_coverage_of_a_calibrated_gaussian():
    from motionprior.metrics import uncertainty_coverage

    g = torch.Generator().manual_seed(0)
    true = torch.randn(400, 20, 3, generator=g, dtype=torch.float64)
    std = torch.full((400, 20), 0.01, dtype=torch.float64)
    pred = true + 0.01 * torch.randn(400, 20, 3, generator=g, dtype=torch.float64)
    share = float(uncertainty_coverage(pred, true, std))
    assert 0.98 < share < 1.0  # isotropic: P(chi2_3 <= 12) = 0.993
    assert float(uncertainty_coverage(pred, true, std / 4)) < 0.5  # overconfident
    with pytest.raises(Exception, match="std of shape"):
        uncertainty_coverage(pred, true, std[:, :5])
