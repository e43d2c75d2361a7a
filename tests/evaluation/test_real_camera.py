"""The real-camera protocol: its cameras, its detector errors and swaps, and its scores."""

import math

import numpy as np
import pytest
import torch

import motionprior as mp
from motionprior.evaluation.real_camera import (BODY_PX_RANGE, DISTANCE_RANGE, HEIGHT_RANGE, MAX_ROLL, PITCH_RANGE,
                                                RealPrediction, SWAP_BODY, clips, detector_errors,
                                                render_camera_case, sample_camera, score_real, swap_labels,
                                                training_renderer)
from motionprior.skeleton import JOINT_INDEX, LR_SWAP
from motionprior.synth import generate_motion

F64 = torch.float64


@pytest.fixture(scope="module")
def walk():
    return generate_motion("walk", num_frames=90, rng=np.random.default_rng(0))


def test_cameras_follow_the_protocol(walk):
    rng = np.random.default_rng(1)
    world = torch.as_tensor(walk.joints, dtype=F64)
    for _ in range(20):
        cam = sample_camera(world, rng)
        pelvis = world[:, JOINT_INDEX["pelvis"]].mean(0)
        dist = math.hypot(cam.position[0] - float(pelvis[0]), cam.position[2] - float(pelvis[2]))
        assert DISTANCE_RANGE[0] - 1e-9 <= dist <= DISTANCE_RANGE[1] + 1e-9
        assert HEIGHT_RANGE[0] <= cam.height <= HEIGHT_RANGE[1]
        assert PITCH_RANGE[0] <= cam.pitch <= PITCH_RANGE[1] and abs(cam.roll) <= MAX_ROLL
        c = cam.to_camera(world)
        uv = mp.camera.perspective_project(c, cam.focal, cam.center)
        assert (c[..., 2] > 0.5).all()
        assert (uv >= 0).all() and (uv[..., 0] < 1920).all() and (uv[..., 1] < 1080).all()
        # the body's height in the image at the clip's middle distance (it walks nearer and further)
        height_px = float((uv[..., 1].amax(1) - uv[..., 1].amin(1)).median())
        assert 0.7 * BODY_PX_RANGE[0] < height_px < 1.3 * BODY_PX_RANGE[1]


def test_case_truth_is_the_camera_view_of_the_world(walk):
    case = render_camera_case(walk, "p_clean", np.random.default_rng(2))
    torch.testing.assert_close(case.truth, case.camera.to_camera(case.world))
    torch.testing.assert_close(case.points2d, mp.camera.perspective_project(case.truth, case.camera.focal,
                                                                           case.camera.center))
    assert 1.4 < case.subject_height < 2.0 and (case.swaps == 0).all()


def test_detector_errors_jitter_drop_and_scatter():
    g = torch.Generator().manual_seed(0)
    pts = 500 + 100 * torch.rand(300, 20, 2, generator=g, dtype=F64)
    out, wild = detector_errors(pts, np.random.default_rng(3))
    gone = torch.isnan(out).any(-1)
    assert 0.08 < float(gone.double().mean()) < 0.13
    assert 0.005 < float(wild.double().mean()) < 0.02
    ok = ~gone & ~wild
    err = (out - pts)[ok].std()
    body = float((pts[..., 1].amax(1) - pts[..., 1].amin(1)).median())
    assert 0.5 * 0.01 * body < float(err) < 1.5 * 0.01 * body


def test_swaps_exchange_the_labels_they_say():
    pts = torch.arange(60 * 20 * 2, dtype=F64).reshape(60, 20, 2)
    out, labels = swap_labels(pts, np.random.default_rng(4), whole_body=True)
    body = labels == SWAP_BODY
    assert 10 <= int(body.sum()) <= 30
    torch.testing.assert_close(out[body], pts[body][:, list(LR_SWAP)])
    untouched = labels == 0
    torch.testing.assert_close(out[untouched], pts[untouched])


def test_scores_of_the_truth_are_zero_and_a_bad_camera_is_seen(walk):
    case = render_camera_case(walk, "p_clean", np.random.default_rng(5))
    s = score_real([RealPrediction(case.truth, pitch=case.camera.pitch, roll=case.camera.roll,
                                   focal=case.camera.focal)], [case], 1.0)
    assert s.p_mpjpe < 1e-6 and s.wa_mpjpe < 1e-6 and s.mpjpe_known < 1e-6 and abs(s.bone_ratio - 1) < 1e-9
    assert s.pitch_error == 0.0 and s.focal_error == 0.0 and s.up_error < 1e-6
    off = score_real([RealPrediction(case.truth, pitch=case.camera.pitch + math.radians(5), roll=case.camera.roll,
                                     focal=1.2 * case.camera.focal)], [case], 1.0)
    assert abs(off.pitch_error - 5.0) < 1e-9 and abs(off.up_error - 5.0) < 1e-6 and abs(off.focal_error - 20.0) < 1e-9


def test_training_renderer_and_clips(walk):
    uv, cam, size = training_renderer("p_swaps")(torch.as_tensor(walk.joints), np.random.default_rng(6))
    assert uv.shape == (90, 20, 2) and cam.shape == (90, 20, 3) and size == (1920, 1080)
    pieces = clips([walk], 40)
    assert [p.num_frames for p in pieces] == [40, 40] and pieces[1].name.endswith("@40")
    with pytest.raises(mp.MotionPriorError, match="variant"):
        render_camera_case(walk, "bogus", np.random.default_rng(0))
