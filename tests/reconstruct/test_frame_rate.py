"""Input at another frame rate than the prior's: resampled for the lift and back."""

import numpy as np
import pytest
import torch

import motionprior as mp
from motionprior.camera import project, to_camera
from motionprior.metrics import acceleration_error, p_mpjpe
from motionprior.reconstruct.frame_rate import resample_frames, resample_points
from motionprior.synth import generate_motion

F64 = torch.float64


def test_a_missing_point_is_missing_wherever_it_is_blended():
    p = torch.arange(10, dtype=F64).reshape(5, 1, 2)
    mask = torch.ones(5, 1, dtype=torch.bool)
    mask[2] = False
    conf = torch.tensor([[1.0], [0.5], [0.0], [0.8], [0.9]], dtype=F64)
    q, m, c = resample_points(p, mask, conf, 20.0, 40.0)         # 9 frames, every other one an input frame
    assert m[:, 0].tolist() == [True, True, True, False, False, False, True, True, True]
    assert torch.isnan(q[~m]).all() and torch.isfinite(q[m]).all()
    assert c[:, 0].tolist() == [1.0, 0.5, 0.5, 0.0, 0.0, 0.0, 0.8, 0.8, 0.9]
    torch.testing.assert_close(q[1, 0], torch.tensor([1.0, 2.0], dtype=F64))  # halfway between frames 0 and 1


def test_resampling_down_and_back_keeps_a_smooth_signal():
    t = torch.arange(90, dtype=F64) / 60.0
    x = torch.sin(2 * torch.pi * 0.8 * t)[:, None]
    down = resample_frames(x, 60.0, 30.0, 45)
    torch.testing.assert_close(down, x[::2])                     # integer ratio: the same samples
    back = resample_frames(down, 30.0, 60.0, 90)
    assert float((back[:-1] - x[:-1]).abs().max()) < 0.01     # the last frame, past the 30 fps grid, is held
    torch.testing.assert_close(back[-1], down[-1])


@pytest.fixture(scope="module")
def walk60():
    m = generate_motion("walk", rng=np.random.default_rng(5), num_frames=40).resample(60.0)  # 30 fps source
    X = torch.as_tensor(m.joints, dtype=F64)
    th = torch.tensor(1.1, dtype=F64)
    y = project(X, th, torch.tensor(150.0, dtype=F64), torch.tensor([320.0, 240.0], dtype=F64))
    return y, to_camera(X, th)


def test_sixty_fps_input_is_lifted_at_the_priors_rate(synth, walk60):
    prior, _, _ = synth
    y, truth = walk60
    assert prior.layout.fps == 30.0
    res = mp.reconstruct(y, prior, fps=60.0, ground_contact=False)
    assert res.joints3d.shape == (y.shape[0], 20, 3) and res.fps == 60.0
    assert res.joint_std.shape == res.inlier_prob.shape == (y.shape[0], 20)
    assert int(res.window_starts.max()) < y.shape[0]
    as_is = mp.reconstruct(y, prior, ground_contact=False)      # every motion seen at half speed
    e_rate, e_as_is = (float(p_mpjpe(r.joints3d.double(), truth)) for r in (res, as_is))
    a_rate, a_as_is = (float(acceleration_error(r.joints3d.double(), truth, 60.0)) for r in (res, as_is))
    assert e_rate < 0.95 * e_as_is, (e_rate, e_as_is)
    assert a_rate < 0.8 * a_as_is, (a_rate, a_as_is)


def test_the_priors_own_rate_changes_nothing(synth, walk60):
    prior, _, _ = synth
    y, _ = walk60
    a = mp.reconstruct(y[:30], prior, ground_contact=False)
    b = mp.reconstruct(y[:30], prior, fps=30.0, ground_contact=False)
    torch.testing.assert_close(a.joints3d, b.joints3d, rtol=0, atol=0)
    for bad in (0.0, -5, float("inf"), "30"):
        with pytest.raises(mp.MotionPriorError, match="fps must be a positive"):
            mp.reconstruct(y[:30], prior, fps=bad)


def test_fifteen_fps_input_goes_to_every_other_frame_and_back(synth):
    prior, _, _ = synth
    m = generate_motion("walk", rng=np.random.default_rng(6), num_frames=60)
    X = torch.as_tensor(m.joints[::2], dtype=F64)                               # 30 frames at 15 fps
    th = torch.tensor(0.6, dtype=F64)
    y = project(X, th, torch.tensor(150.0, dtype=F64), torch.tensor([320.0, 240.0], dtype=F64))
    truth = to_camera(X, th)
    res = mp.reconstruct(y, prior, fps=15.0, ground_contact=False)
    assert res.joints3d.shape == (30, 20, 3) and res.fps == 15.0
    as_is = mp.reconstruct(y, prior, ground_contact=False)                      # every motion seen at double speed
    e_rate, e_as_is = (float(p_mpjpe(r.joints3d.double(), truth)) for r in (res, as_is))
    assert e_rate < 0.95 * e_as_is, (e_rate, e_as_is)
