"""One skeleton per sequence: constant bone lengths, and the optional temporal smoothing."""

import numpy as np
import torch

from motionprior import BONES
from motionprior.camera import project
from motionprior.reconstruct import reconstruct
from motionprior.reconstruct.bones import fix_bone_lengths, sequence_bone_lengths
from motionprior.synth import generate_motion

F64 = torch.float64


def _lengths(x):
    c, p = torch.tensor(BONES).T
    return (x[:, c] - x[:, p]).norm(dim=-1)


def _walk():
    return torch.as_tensor(generate_motion("walk", rng=np.random.default_rng(5), num_frames=60).joints, dtype=F64)


def test_a_true_skeleton_is_left_alone():
    walk = _walk()
    torch.testing.assert_close(fix_bone_lengths(walk), walk, atol=1e-6, rtol=0)


def test_noisy_bones_come_back_to_the_median_and_closer_to_the_truth():
    walk = _walk()
    noisy = walk + 0.01 * torch.randn(walk.shape, dtype=F64, generator=torch.Generator().manual_seed(0))
    fixed = fix_bone_lengths(noisy, sweeps=30)
    target = sequence_bone_lengths(noisy)
    assert float((_lengths(fixed) - target).abs().max()) < 1e-3
    assert float(_lengths(noisy).std(0).mean()) > 5e-3
    err = lambda x: float((x - walk).norm(dim=-1).mean())
    assert err(fixed) < err(noisy), (err(fixed), err(noisy))


def test_the_certain_end_of_a_bone_stays():
    walk = _walk()
    stretched = walk.clone()
    stretched[:, 6] = walk[:, 5] + 1.3 * (walk[:, 6] - walk[:, 5])      # l_wrist: forearm 30 % long
    var = torch.ones(walk.shape[:2], dtype=F64)
    var[:, 6] = 1e6                                                     # the wrist is uncertain
    lengths = sequence_bone_lengths(walk)
    fixed = fix_bone_lengths(stretched, var, lengths, sweeps=30)
    assert float((fixed[:, 5] - walk[:, 5]).norm(dim=-1).max()) < 1e-3   # the elbow did not move
    assert float((fixed[:, 6] - walk[:, 6]).norm(dim=-1).max()) < 2e-3   # the wrist came back


def test_reconstruct_smoothing_lowers_the_output_acceleration(synth_prior):
    y = project(_walk(), torch.tensor(0.4, dtype=F64), torch.tensor(150.0, dtype=F64), torch.tensor([320.0, 240.0], dtype=F64))
    y = y + 2.0 * torch.randn(y.shape, dtype=F64, generator=torch.Generator().manual_seed(1))
    acc = lambda r: float((r.joints3d[2:] - 2 * r.joints3d[1:-1] + r.joints3d[:-2]).norm(dim=-1).mean())
    plain = reconstruct(y, synth_prior, ground_contact=False)
    smooth = reconstruct(y, synth_prior, ground_contact=False, smooth_s=0.05)
    assert acc(smooth) < 0.9 * acc(plain), (acc(smooth), acc(plain))
