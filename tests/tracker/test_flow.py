import numpy as np
import pytest
import torch

from motionprior import MotionPriorError
from motionprior.skeleton import JOINT_INDEX, JOINT_NAMES
from motionprior.synth import generate_motion
from motionprior.synth.video import render_video
from motionprior.tracker.body import constants_from_points, fit_parameters
from motionprior.tracker.config import TrackerConfig
from motionprior.tracker.flow import part_motion_points, flow_prediction
from motionprior.tracker.pyramid import image_pyramid
from motionprior.tracker.track import _JOINT_PARTS, depth_orders, fit_frame_at, track

ARMS = [JOINT_INDEX[f"{s}_{j}"] for s in "lr" for j in ("elbow", "wrist", "hand")]


def _patch(h=10, w=20, x0=20.0, y0=30.0):
    A = torch.tensor([[[1.0, 0.0, x0], [0.0, 1.0, y0]]], dtype=torch.float64)
    return A, torch.ones(1, h, w)


def test_a_rotating_patch_moves_its_ends_by_the_rotation():
    # the flow of a rotation by 10 degrees about (30, 35), the patch's centre
    H, W = 80, 80
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float64)
    c, s = np.cos(np.radians(10)), np.sin(np.radians(10))
    dx, dy = xx - 30.0, yy - 35.0
    fwd = np.stack([c * dx - s * dy - dx, s * dx + c * dy - dy], -1).astype(np.float32)
    # the backward flow of the rotation back, so that every pixel is consistent
    bwd = np.stack([c * dx + s * dy - dx, -s * dx + c * dy - dy], -1).astype(np.float32)
    A, sup = _patch(w=21, x0=20.0, y0=30.0)
    pts = np.array([[20.0, 35.0], [40.0, 35.0]])
    out = part_motion_points((fwd, bwd), 1.0, A, sup, pts, [[0], [0]], 0.5)
    want = np.array([[30.0 - 10 * c, 35.0 - 10 * s], [30.0 + 10 * c, 35.0 + 10 * s]])
    np.testing.assert_allclose(out, want, atol=0.05)


def test_inconsistent_or_hidden_pixels_predict_nothing():
    fwd = np.tile(np.float32([4.0, 0.0]), (60, 80, 1))
    A, sup = _patch()
    pts = np.array([[20.0, 35.0], [39.0, 35.0]])
    # the backward flow disagrees everywhere: no pixel is trusted
    out = part_motion_points((fwd, np.zeros_like(fwd)), 1.0, A, sup, pts, [[0], [0]], 1.0)
    assert np.isnan(out).all()
    # the part hidden (support 0): nothing; the point of no part: nothing
    out = part_motion_points((fwd, -fwd), 1.0, A, torch.zeros_like(sup), pts, [[0], [0]], 1.0)
    assert np.isnan(out).all()
    out = part_motion_points((fwd, -fwd), 1.0, A, sup, pts, [[0], []], 1.0)
    np.testing.assert_allclose(out[0], [24.0, 35.0], atol=1e-6)
    assert np.isnan(out[1]).all()


def test_the_flow_follows_a_rendered_shift_of_the_arms():
    m = generate_motion("wave_one_arm", num_frames=2, rng=np.random.default_rng(0))
    vid = render_video(m.slice(0, 1), image_size=(240, 240), body_height_px=180, seed=1)
    frame = vid.frames[0]
    moved = np.roll(frame, (2, 5), axis=(0, 1))         # the whole picture 5 px right, 2 px down
    pts = torch.as_tensor(vid.points2d[0], dtype=torch.float32)
    const = constants_from_points(pts)
    cfg = TrackerConfig(flow_weight=1.0)
    fit = fit_frame_at(image_pyramid(frame, 1), const, fit_parameters(pts, const), depth_orders()[0].float(), cfg)
    pred = flow_prediction(frame, moved, fit, const, _JOINT_PARTS, 180.0, cfg)
    seen = torch.isfinite(pred.points).all(-1)
    assert seen[ARMS].sum() >= 4 and not seen[[j for j in range(len(JOINT_NAMES)) if j not in ARMS]].any()
    shift = pred.points[seen] - fit.points[seen]
    torch.testing.assert_close(shift, torch.tensor([5.0, 2.0]).expand_as(shift), atol=0.5, rtol=0)
    assert flow_prediction(frame, moved, fit, const, _JOINT_PARTS, 180.0, TrackerConfig()) is None


def test_the_flow_keeps_the_arms_through_a_jump():
    m = generate_motion("wave_one_arm", num_frames=1, rng=np.random.default_rng(0))
    vid = render_video(m, image_size=(240, 240), body_height_px=180, seed=1)
    frames = np.stack([vid.frames[0], np.roll(vid.frames[0], (0, 8), axis=(0, 1))])   # 8 px right at once

    def worst_arm_error(**options):
        tr = track(frames, vid.points2d[0], motion_weight=0.0, **options)
        return float(np.abs(tr.points[1, ARMS] - vid.points2d[0, ARMS] - [8.0, 0.0]).max())

    assert worst_arm_error(flow_weight=1.0) < 0.5 * worst_arm_error()


def test_bad_flow_options_are_refused():
    with pytest.raises(MotionPriorError, match="flow_sigma"):
        TrackerConfig(flow_sigma=0.0)
    with pytest.raises(MotionPriorError, match="flow_weight"):
        TrackerConfig(flow_weight=-1.0)
