"""Body proportions of the 2D source matched to the prior's, and given back to the 3D."""

import numpy as np
import torch

from motionprior.camera import project, to_camera
from motionprior.metrics import p_mpjpe
from motionprior.reconstruct import reconstruct
from motionprior.reconstruct.posterior import PriorTensors
from motionprior.reconstruct.proportions import bone_factors, prior_bone_lengths, rescale_bones
from motionprior.skeleton import JOINT_INDEX, PARENTS
from motionprior.synth import generate_motion

F64 = torch.float64
LIMBS = [JOINT_INDEX[n] for s in "lr" for n in (f"{s}_elbow", f"{s}_wrist", f"{s}_knee", f"{s}_ankle")]


def _factors(**by_name) -> torch.Tensor:
    f = torch.ones(20, dtype=F64)
    for name, v in by_name.items():
        for side in "lr":
            f[JOINT_INDEX[f"{side}_{name}"]] = v
    return f


def _bone_lengths(x: torch.Tensor) -> torch.Tensor:
    par = torch.tensor([max(p, 0) for p in PARENTS])
    return (x - x[..., par, :]).norm(dim=-1)


def test_rescale_round_trip_and_missing_parents():
    x = torch.randn(6, 20, 3, dtype=F64, generator=torch.Generator().manual_seed(0))
    f = torch.rand(20, dtype=F64, generator=torch.Generator().manual_seed(1)) + 0.5
    torch.testing.assert_close(rescale_bones(rescale_bones(x, f), 1 / f), x)
    torch.testing.assert_close(_bone_lengths(rescale_bones(x, f))[:, 1:], f[1:] * _bone_lengths(x)[:, 1:])
    # a missing elbow: the wrist hangs from the shoulder, exact when both bones share a factor
    two = torch.full((20,), 2.0, dtype=F64)
    gap = x.clone()
    gap[0, JOINT_INDEX["l_elbow"]] = float("nan")
    out = rescale_bones(gap, two)
    assert torch.isnan(out[0, JOINT_INDEX["l_elbow"]]).all()
    torch.testing.assert_close(out[0, JOINT_INDEX["l_wrist"]], rescale_bones(x, two)[0, JOINT_INDEX["l_wrist"]])
    # a missing pelvis: every observed point stays observed
    gap[1, 0] = float("nan")
    assert torch.isfinite(rescale_bones(gap, f)[1, 1:]).all()


def test_a_suspect_point_is_rescaled_but_drags_no_child():
    x = torch.randn(4, 20, 3, dtype=F64, generator=torch.Generator().manual_seed(2))
    f = torch.rand(20, dtype=F64, generator=torch.Generator().manual_seed(3)) + 0.5
    elbow, wrist = JOINT_INDEX["l_elbow"], JOINT_INDEX["l_wrist"]
    anchors = torch.ones(4, 20, dtype=torch.bool)
    anchors[:, elbow] = False
    out = rescale_bones(x, f, anchors=anchors)
    gap = x.clone()
    gap[:, elbow] = float("nan")
    torch.testing.assert_close(out[:, wrist], rescale_bones(gap, f)[:, wrist])   # hangs from the shoulder
    torch.testing.assert_close(out[:, elbow], rescale_bones(x, f)[:, elbow])     # its parent is sound


def test_bone_factors_recover_the_source_proportions():
    walk = torch.as_tensor(generate_motion("walk", rng=np.random.default_rng(3), num_frames=90).joints, dtype=F64)
    ref = _bone_lengths(walk).mean(0)
    true = _factors(knee=1.15, ankle=0.7, elbow=1.1, wrist=0.85)
    y = project(rescale_bones(walk, true), torch.tensor(0.3, dtype=F64), torch.tensor(200.0, dtype=F64),
                torch.tensor([320.0, 240.0], dtype=F64))
    est, used = bone_factors(y, torch.ones(90, 20, dtype=torch.bool), ref, tolerance=0.0)
    torch.testing.assert_close(used, ref)
    ratio = est[LIMBS] / true[LIMBS]
    assert float((ratio / ratio.median() - 1).abs().max()) < 0.05, ratio
    # the prior's own proportions (no change) give factors near 1
    same = project(walk, torch.tensor(0.3, dtype=F64), torch.tensor(200.0, dtype=F64), torch.zeros(2, dtype=F64))
    one, _ = bone_factors(same, torch.ones(90, 20, dtype=torch.bool), ref)
    assert float((one[LIMBS] - 1).abs().max()) < 0.05, one
    # the nearest of several profiles (rigs) is the reference
    other = ref * torch.where(torch.arange(20) % 2 == 0, 1.3, 0.8).to(F64)
    c2, used2 = bone_factors(y, torch.ones(90, 20, dtype=torch.bool), torch.stack([other, ref]), tolerance=0.0)
    torch.testing.assert_close(used2, ref)
    torch.testing.assert_close(c2, est)
    # too few frames, or bones short against the noise: nothing is changed
    assert torch.equal(bone_factors(y[:20], torch.ones(20, 20, dtype=torch.bool), ref)[0], torch.ones(20, dtype=F64))
    assert torch.equal(bone_factors(y, torch.ones(90, 20, dtype=torch.bool), ref, noise=50.0)[0], torch.ones(20, dtype=F64))


def test_reconstruct_gives_back_another_rigs_proportions(synth_prior):
    walk = torch.as_tensor(generate_motion("walk", rng=np.random.default_rng(11), num_frames=60).joints, dtype=F64)
    assert prior_bone_lengths(PriorTensors.from_prior(synth_prior)).shape == (synth_prior.num_components, 20)
    # another rig: the same motion with shins a third shorter and longer thighs
    other = rescale_bones(walk, _factors(knee=1.2, ankle=0.65))
    th = torch.tensor(0.7, dtype=F64)
    y = project(other, th, torch.tensor(150.0, dtype=F64), torch.tensor([320.0, 240.0], dtype=F64))
    true_cam = to_camera(other, th)
    on = reconstruct(y, synth_prior, ground_contact=False)
    off = reconstruct(y, synth_prior, ground_contact=False, adapt_proportions=False)
    shin, thigh = JOINT_INDEX["l_ankle"], JOINT_INDEX["l_knee"]
    assert float(on.bone_factors[shin] / on.bone_factors[thigh]) < 0.75, on.bone_factors
    assert torch.equal(off.bone_factors, torch.ones(20))
    # the 3D takes the source's shins, and fits it better than the synth_prior's proportions do
    ratio = lambda x: float(_bone_lengths(x.double()).mean(0)[shin] / _bone_lengths(x.double()).mean(0)[thigh])
    want = ratio(true_cam)
    assert abs(ratio(on.joints3d) - want) < 0.5 * abs(ratio(off.joints3d) - want), (ratio(on.joints3d), ratio(off.joints3d), want)
    e_on, e_off = float(p_mpjpe(on.joints3d.double(), true_cam)), float(p_mpjpe(off.joints3d.double(), true_cam))
    assert e_on < e_off, (e_on, e_off)
