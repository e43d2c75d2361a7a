"""Baselines for the reconstruction evaluation: flat, MLP lifter (Martinez 2017), NN snippets."""

import math
import os

import pytest
import torch

from motionprior.baselines import (MLPLifter, NearestSnippetLifter, estimate_scale, fill_missing,
                                   flat_lift, train_mlp_lifter)
from motionprior.baselines.nearest import _align_depths
from motionprior.camera import project, to_camera
from motionprior.datasets import split_by_subject
from motionprior.errors import CheckpointError, MotionPriorError
from motionprior.metrics import mpjpe, p_mpjpe
from motionprior.skeleton import JOINT_INDEX
from motionprior.synth import generate_dataset

F64 = torch.float64
PELVIS, HEAD = JOINT_INDEX["pelvis"], JOINT_INDEX["head"]


def render(motion, theta, scale=150.0, offset=(320.0, 240.0)):
    """(pixels (T, J, 2), camera-frame truth (T, J, 3)) of a motion seen at yaw ``theta``."""
    X = torch.as_tensor(motion.joints, dtype=F64)
    th = torch.tensor(theta, dtype=F64)
    uv = project(X, th, torch.tensor(scale, dtype=F64), torch.tensor(offset, dtype=F64))
    return uv, to_camera(X, th)


def reprojection_rms(out, uv):
    """Fit ``uv ~ s * out[..., :2] + t`` (one s, t per sequence) over visible points; return the
    RMS residual in the output's units (metres) and the fitted s."""
    seen = ~torch.isnan(uv[..., 0])
    x, y = out[..., :2].to(F64)[seen], uv[seen]
    xc, yc = x - x.mean(0), y - y.mean(0)
    s = (xc * yc).sum() / (xc * xc).sum()
    return float((s * xc - yc).pow(2).sum(-1).mean().sqrt() / s), float(s)


def depth_correlation(out, cam):
    """Correlation of pelvis-relative depth of a prediction and the truth."""
    a = (out[..., 2] - out[:, PELVIS : PELVIS + 1, 2]).to(F64).flatten()
    b = (cam[..., 2] - cam[:, PELVIS : PELVIS + 1, 2]).flatten()
    a, b = a - a.mean(), b - b.mean()
    return float((a * b).sum() / (a.norm() * b.norm()))


def with_missing(uv, seed=0, rate=0.2):
    """``uv`` with random points, all of the left wrist, and all of frame 5 set to NaN."""
    g = torch.Generator().manual_seed(seed)
    uv = uv.clone()
    uv[torch.rand(uv.shape[:2], generator=g) < rate] = float("nan")
    uv[:, JOINT_INDEX["l_wrist"]] = float("nan")
    uv[5] = float("nan")
    return uv


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def split():
    return split_by_subject(generate_dataset(8, 4, num_frames=120, seed=0), val_subjects=["synth_s00"])


@pytest.fixture(scope="module")
def lifter(split):
    return train_mlp_lifter(split.train, epochs=6, width=256, batch_size=64, seed=0)


@pytest.fixture(scope="module")
def nn_lifter(split):
    return NearestSnippetLifter.from_motions(split.train)


# -- flat and the scale estimate -------------------------------------------------------------------

def test_scale_estimate_is_close_equivariant_and_translation_free(split):
    uv, _ = render(split.val[0], 0.8, scale=150.0)
    s = estimate_scale(uv)
    assert 0.85 * 150 < s < 1.15 * 150  # bodies are 1.50-1.95 m, the reference about 1.70 m
    assert estimate_scale(2.0 * uv + 17.0) == pytest.approx(2.0 * s, rel=1e-9)
    # yaw barely matters: the measuring segments are near vertical
    assert estimate_scale(render(split.val[0], 2.4, scale=150.0)[0]) == pytest.approx(s, rel=0.1)


def test_flat_lift_is_the_scaled_image(split):
    uv, cam = render(split.val[1], 1.1)
    out = flat_lift(uv)
    assert out.shape == (uv.shape[0], 20, 3) and out.dtype == torch.float32
    assert (out[..., 2] == 0).all()
    rms, s = reprojection_rms(out, uv)
    assert rms < 1e-5 and s == pytest.approx(estimate_scale(uv), rel=1e-5)
    # camera frame: y down, so the head is above (smaller y than) the pelvis
    assert (out[:, HEAD, 1] < out[:, PELVIS, 1]).all()
    torch.testing.assert_close(flat_lift(uv, scale=150.0)[..., :2].double(),
                               (uv - uv[:, PELVIS].mean(0)) / 150.0, atol=1e-5, rtol=0)


def test_fill_missing_interpolates_in_time():
    p = torch.zeros(5, 20, 2, dtype=F64)
    p[:, 3, 0] = torch.arange(5, dtype=F64) * 10
    p[1:4, 3] = float("nan")
    p[:, 7] = float("nan")  # never seen: the frame's mean
    q = fill_missing(p)
    assert q[:, 3, 0].tolist() == [0.0, 10.0, 20.0, 30.0, 40.0]
    torch.testing.assert_close(q[:, 7], q[:, [i for i in range(20) if i != 7]].mean(1))


# -- MLP lifter ------------------------------------------------------------------------------------

def test_mlp_beats_flat_on_held_out_subject(split, lifter):
    flat_err, mlp_err = [], []
    for i, m in enumerate(split.val):
        uv, cam = render(m, 0.5 + 1.3 * i, scale=120.0 + 40 * i)
        out = lifter.lift(uv)
        assert out.shape == cam.shape and torch.isfinite(out).all()
        flat_err.append(float(p_mpjpe(flat_lift(uv), cam)))
        mlp_err.append(float(p_mpjpe(out, cam)))
    flat_mean, mlp_mean = sum(flat_err) / len(flat_err), sum(mlp_err) / len(mlp_err)
    assert mlp_mean < 0.8 * flat_mean, (mlp_mean, flat_mean)


def test_mlp_output_is_in_the_camera_frame(split, lifter):
    uv, cam = render(split.val[0], 2.0)
    out = lifter.lift(uv)
    rms, s = reprojection_rms(out, uv)
    assert s > 0 and rms < 0.1  # x right, y down: the output's x, y match the image (a body is ~1.7 m)
    assert depth_correlation(out, cam) > 0.5  # z away from the camera
    assert out[:, PELVIS, 2].abs().max() < 1e-6
    kept = lifter.lift(uv, observed_xy=True)
    rms, s = reprojection_rms(kept, uv)
    assert rms < 1e-5 and s == pytest.approx(estimate_scale(uv, lifter.ref_lengths), rel=1e-5)
    torch.testing.assert_close(kept[..., 2], out[..., 2])


def test_mlp_handles_missing_points(split, lifter):
    uv, cam = render(split.val[2], 4.0)
    clean = float(p_mpjpe(lifter.lift(uv), cam))
    out = lifter.lift(with_missing(uv))
    assert torch.isfinite(out).all()
    assert float(p_mpjpe(out, cam)) < 1.5 * clean + 0.02
    # the never-seen left wrist is imputed in place: about a forearm from the elbow
    wrist, elbow = JOINT_INDEX["l_wrist"], JOINT_INDEX["l_elbow"]
    forearm = float((cam[:, wrist] - cam[:, elbow]).norm(dim=-1).mean())
    predicted = float((out[:, wrist] - out[:, elbow]).norm(dim=-1).mean())
    assert 0.6 * forearm < predicted < 1.4 * forearm
    # the frame with no visible point is interpolated from its neighbours
    torch.testing.assert_close(out[5], (out[4] + out[6]) / 2)


def test_mlp_training_is_deterministic_and_leaves_global_rng_alone(split):
    motions = split.train[:3]
    state = torch.get_rng_state()
    a = train_mlp_lifter(motions, epochs=1, width=32, batch_size=64, seed=3)
    assert torch.equal(torch.get_rng_state(), state)
    b = train_mlp_lifter(motions, epochs=1, width=32, batch_size=64, seed=3)
    c = train_mlp_lifter(motions, epochs=1, width=32, batch_size=64, seed=4)
    for k, v in a.state_dict().items():
        assert torch.equal(v, b.state_dict()[k]), k
    assert not torch.equal(a.out.weight, c.out.weight)
    uv, _ = render(split.val[0], 1.0)
    assert torch.equal(a.lift(uv), b.lift(uv))


def test_mlp_save_load_roundtrip(tmp_path, split, lifter):
    path = lifter.save(tmp_path / "sub" / "mlp.pt")
    assert os.listdir(path.parent) == ["mlp.pt"]  # the temporary file is gone
    loaded = MLPLifter.load(path)
    uv, _ = render(split.val[0], 3.0)
    torch.testing.assert_close(loaded.lift(uv), lifter.lift(uv), atol=0, rtol=0)
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError):
        MLPLifter.load(tmp_path / "bad.pt")
    torch.save({"format": "something else"}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError):
        MLPLifter.load(tmp_path / "other.pt")


# -- nearest snippets ------------------------------------------------------------------------------

def test_nn_recovers_a_training_motion(split, nn_lifter):
    uv, cam = render(split.train[5], 1.234, scale=180.0)  # yaw between grid values
    out = nn_lifter.lift(uv)
    assert out.shape == cam.shape
    assert float(p_mpjpe(out, cam)) < 0.005
    assert float(mpjpe(out, cam)) < 0.005  # the snippets carry metres: no scale to fix
    # depth offsets agree between windows: one translation aligns the whole sequence
    diff = out.double() - cam
    assert float((diff - diff.mean((0, 1))).norm(dim=-1).mean()) < 0.01
    assert abs(float(out[:, PELVIS, 2].mean())) < 1e-5


def test_nn_output_is_in_the_camera_frame_on_held_out(split, nn_lifter):
    uv, cam = render(split.val[3], 5.0)
    out = nn_lifter.lift(uv, stride=3)
    rms, s = reprojection_rms(out, uv)
    assert s > 0 and rms < 0.08
    assert depth_correlation(out, cam) > 0.5
    assert float(p_mpjpe(out, cam)) < float(p_mpjpe(flat_lift(uv), cam))


def test_nn_handles_missing_points_and_short_input(split, nn_lifter):
    uv, cam = render(split.train[2], 0.3)
    out = nn_lifter.lift(with_missing(uv), stride=2)
    assert torch.isfinite(out).all()
    assert float(p_mpjpe(out, cam)) < 0.02
    short = nn_lifter.lift(uv[:7])  # shorter than one snippet
    assert short.shape == (7, 20, 3) and float(p_mpjpe(short, cam[:7])) < 0.01


def test_nn_subsamples_and_refines_yaw(split):
    lifter = NearestSnippetLifter.from_motions(split.train[:2], max_snippets=50)
    assert lifter.num_snippets == 50
    one = NearestSnippetLifter(lifter.snippets[:1], num_thetas=12)
    uv, _ = render(split.train[0], 0.0)
    _, match, starts = one.lift(uv[:11], return_match=True)
    # the only snippet, seen at some yaw: its own render is matched exactly at that yaw
    uv1 = project(one.snippets[0].reshape(-1, 3), torch.tensor(0.61, dtype=F64),
                  torch.tensor(90.0, dtype=F64), torch.zeros(2, dtype=F64)).reshape(11, 20, 2)
    _, match, _ = one.lift(uv1, return_match=True)
    assert abs(float(match.theta[0]) - 0.61) < 2 * math.pi / 12 / 10
    assert float(match.scale[0]) == pytest.approx(90.0, rel=0.01)


def test_align_depths_is_least_squares():
    g = torch.Generator().manual_seed(0)
    L, starts = 5, torch.tensor([0, 2, 4, 5, 7, 20, 21])  # two groups of overlapping windows
    zmean = torch.randn(len(starts), L, generator=g, dtype=F64)
    zpelvis = torch.randn(len(starts), generator=g, dtype=F64)
    d = _align_depths(zmean, zpelvis, starts, L)

    def cost(d):
        total = 0.0
        for i in range(len(starts)):
            for j in range(i + 1, len(starts)):
                gap = int(starts[j] - starts[i])
                if gap < L:
                    total = total + ((zmean[i, gap:] + d[i]) - (zmean[j, : L - gap] + d[j])).pow(2).sum()
        return total

    dv = d.clone().requires_grad_(True)
    grad, = torch.autograd.grad(cost(dv), dv)
    assert grad.abs().max() < 1e-8  # stationary: the least-squares offsets
    for group in (slice(0, 5), slice(5, 7)):
        assert abs(float((zpelvis[group] + d[group]).mean())) < 1e-10


# -- input checks ----------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", [torch.zeros(10, 19, 2), torch.zeros(10, 20, 3), torch.zeros(20, 2),
                                 torch.full((10, 20, 2), float("nan")), torch.full((3, 20, 2), float("inf"))])
def test_bad_input_raises(bad, lifter, nn_lifter):
    for fn in (flat_lift, lifter.lift, nn_lifter.lift, estimate_scale):
        with pytest.raises(MotionPriorError):
            fn(bad)


def test_bad_snippets_raise():
    with pytest.raises(MotionPriorError):
        NearestSnippetLifter(torch.zeros(4, 659))
    with pytest.raises(MotionPriorError):
        NearestSnippetLifter(torch.zeros(0, 660))
    with pytest.raises(MotionPriorError):
        train_mlp_lifter([], epochs=1)
