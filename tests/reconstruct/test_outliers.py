"""The temporal outlier screen before the EM."""

import numpy as np
import torch

from motionprior.camera import project, to_camera
from motionprior.metrics import p_mpjpe
from motionprior.reconstruct import reconstruct
from motionprior.reconstruct.outliers import running_median, temporal_outliers
from motionprior.reconstruct.proportions import rescale_bones
from motionprior.skeleton import JOINT_INDEX
from motionprior.synth import generate_motion

F64 = torch.float64


def _walk_2d(seed: int, frames: int = 60, noise: float = 0.0) -> tuple[torch.Tensor, torch.Tensor]:
    walk = torch.as_tensor(generate_motion("walk", rng=np.random.default_rng(seed), num_frames=frames).joints, dtype=F64)
    th = torch.tensor(0.9, dtype=F64)
    y = project(walk, th, torch.tensor(150.0, dtype=F64), torch.tensor([320.0, 240.0], dtype=F64))
    y = y + noise * torch.randn(y.shape, dtype=F64, generator=torch.Generator().manual_seed(seed))
    return walk, y


def _corrupt(y: torch.Tensor, share: float, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    rng = np.random.default_rng(seed)
    out = torch.as_tensor(rng.random(y.shape[:2]) < share)
    lo, hi = y.reshape(-1, 2).amin(0), y.reshape(-1, 2).amax(0)
    fake = torch.as_tensor(rng.uniform(size=y.shape)) * (hi - lo) * 2 + lo - (hi - lo) / 2
    # only points well away from their true place count as outliers here
    out &= (fake - y).norm(dim=-1) > 0.2 * (hi - lo).norm()
    return torch.where(out[..., None], fake, y), out


def test_running_median_ignores_nan_and_needs_half_the_window():
    x = np.array([1.0, 2.0, 100.0, 4.0, 5.0, np.nan, np.nan, np.nan, 9.0])
    med = running_median(x, 3)
    assert med[2] == 4.0 and med[1] == 2.0          # the spike is gone
    assert np.isnan(med[6])                          # one finite value of three
    assert med[5] == 5.0 or np.isnan(med[5])


def test_screen_flags_isolated_outliers_and_nothing_else():
    _, y = _walk_2d(3, noise=2.0)
    mask = torch.ones(y.shape[:2], dtype=torch.bool)
    assert not temporal_outliers(y, mask).any()      # clean motion with noise: nothing flagged
    bad, out = _corrupt(y, 0.05, 0)
    flagged = temporal_outliers(bad, mask)
    assert out.sum() > 20
    assert bool(flagged[out].all())
    assert float(flagged[~out].float().mean()) < 0.005
    # a missing point is never flagged, and an all-missing input flags nothing
    mask[out] = False
    assert not (temporal_outliers(bad, mask) & ~mask).any()
    assert not temporal_outliers(bad, torch.zeros_like(mask)).any()


def test_screen_keeps_another_rigs_points_with_outliers(synth_prior):
    """Outliers on a body whose proportions are adapted must not drag their children off."""
    walk, _ = _walk_2d(11)
    f = torch.ones(20, dtype=F64)
    for side in "lr":
        f[JOINT_INDEX[f"{side}_knee"]], f[JOINT_INDEX[f"{side}_ankle"]] = 1.2, 0.65
    other = rescale_bones(walk, f)
    th = torch.tensor(0.7, dtype=F64)
    y = project(other, th, torch.tensor(150.0, dtype=F64), torch.tensor([320.0, 240.0], dtype=F64))
    bad, out = _corrupt(y, 0.05, 1)
    on = reconstruct(bad, synth_prior, ground_contact=False)
    off = reconstruct(bad, synth_prior, ground_contact=False, outlier_screen=0.0)
    rejected = lambda r: float((r.inlier_prob.double()[~out] < 0.5).double().mean())
    assert rejected(on) < 0.02, rejected(on)
    assert rejected(on) < rejected(off), (rejected(on), rejected(off))
    assert float((on.inlier_prob.double()[out] < 0.5).double().mean()) > 0.95
    truth = to_camera(other, th)
    assert float(p_mpjpe(on.joints3d.double(), truth)) <= float(p_mpjpe(off.joints3d.double(), truth))
