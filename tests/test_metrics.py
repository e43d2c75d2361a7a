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


def _rotation(seed: int) -> torch.Tensor:
    q, _ = torch.linalg.qr(torch.randn(3, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(seed)))
    return q * torch.sign(torch.det(q))


def test_world_metrics_ignore_a_rotation_of_the_frame_and_see_the_trajectory():
    from motionprior import metrics

    g = torch.Generator().manual_seed(3)
    T = 230
    path = torch.cumsum(0.02 * torch.randn(T, 1, 3, dtype=torch.float64, generator=g), 0)
    true = 0.3 * torch.randn(T, 20, 3, dtype=torch.float64, generator=g) + path
    R = _rotation(4)
    moved = 1.3 * true @ R.T + torch.tensor([1.0, -2.0, 5.0], dtype=torch.float64)
    for fn in (metrics.wa_mpjpe, metrics.w_mpjpe):
        assert float(fn(moved, true)) < 1e-9
    assert float(metrics.root_translation_error(true @ R.T + 3.0, true)) < 1e-9
    assert abs(float(metrics.bone_length_ratio(moved, true)) - 1.3) < 1e-9
    # a trajectory that drifts counts in the world metrics, not in the per-frame P-MPJPE
    drift = true + torch.linspace(0.0, 1.0, T, dtype=torch.float64)[:, None, None] * torch.tensor([1.0, 0.0, 0.0])
    assert float(metrics.p_mpjpe(drift, true)) < 1e-9
    assert float(metrics.wa_mpjpe(drift, true)) > 0.05 and float(metrics.w_mpjpe(drift, true)) > 0.1


def test_jitter_and_foot_sliding_measure_their_units():
    from motionprior import metrics

    T = 40
    still = torch.zeros(T, 20, 3, dtype=torch.float64)
    assert float(metrics.jitter(still, 30.0)) == 0.0
    cubic = still + (torch.arange(T, dtype=torch.float64) ** 3)[:, None, None] * torch.tensor([1e-3, 0.0, 0.0])
    assert abs(float(metrics.jitter(cubic, 30.0)) / (6e-3 * 30 ** 3) - 1) < 1e-6   # d3/dt3 of t^3 is 6
    slide = still + (0.004 * torch.arange(T, dtype=torch.float64))[:, None, None] * torch.tensor([1.0, 0.0, 0.0])
    assert abs(float(metrics.foot_sliding(slide, still)) - 0.004) < 1e-12           # planted truth, 4 mm / frame
