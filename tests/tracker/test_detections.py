import numpy as np
import pytest
import torch

from motionprior import MotionPriorError
from motionprior.io.keypoints2d import Keypoints2D
from motionprior.skeleton import JOINT_INDEX
from motionprior.tracker.config import TrackerConfig
from motionprior.tracker.detections import as_detections
from motionprior.tracker.track import track

from tests.tracker.test_tracker import _pose, _still_video


def test_detections_carry_the_track_through_a_jump_the_image_term_misses():
    shift = (30.0, -10.0)
    frames, p0, p1 = _still_video(_pose(1), frames=4, shift=shift)
    rng = np.random.default_rng(0)
    det = np.concatenate([p0[None], np.repeat(p1[None], 3, 0)]) + rng.normal(0, 1.5, (4, 20, 2))
    alone = track(frames, p0)
    guided = track(frames, p0, detections=det)
    err_alone = np.linalg.norm(alone.points[-1] - p1, axis=-1).mean()
    err_guided = np.linalg.norm(guided.points[-1] - p1, axis=-1).mean()
    assert err_alone > 20.0, err_alone     # the patch fit alone stays near the old place
    assert err_guided < 2.0, err_guided


def test_wrong_detections_drag_little_under_the_robust_penalty():
    frames, p0, _ = _still_video(_pose(2), frames=5)
    det = np.repeat(p0[None], 5, 0).copy()
    bad = [JOINT_INDEX[n] for n in ("l_wrist", "r_knee", "head")]
    det[1:, bad] += np.array([50.0, -40.0])
    robust = track(frames, p0, detections=det)
    quadratic = track(frames, p0, detections=det, detection_robust=0.0)
    moved = lambda tr: np.linalg.norm(tr.points[:, bad] - p0[bad], axis=-1).max()
    # the detections are 64 px off in every frame, on a 150 px body
    assert moved(quadratic) > 40.0, moved(quadratic)
    assert moved(robust) < 0.1 * 150 and moved(robust) < 0.25 * moved(quadratic), (moved(robust), moved(quadratic))


def test_low_confidence_and_missing_detections_are_left_out():
    pts = np.full((3, 20, 2), 10.0, np.float32)
    pts[1, 4] = np.nan
    conf = np.ones((3, 20), np.float32)
    conf[2, 7] = 0.2
    kp = Keypoints2D(pts, conf, 64, 48, 30.0, "mem")
    d = as_detections(kp, 3, (48, 64))
    cfg = TrackerConfig()
    p1, p2 = d.prediction(1, 100.0, cfg), d.prediction(2, 100.0, cfg)
    assert torch.isnan(p1.points[4]).all() and torch.isfinite(p1.points[5]).all()
    assert torch.isnan(p2.points[7]).all()
    assert float(p1.sigma[0]) == pytest.approx(cfg.detection_sigma * 100.0)
    assert d.prediction(1, 100.0, TrackerConfig(detection_weight=0.0)) is None
    assert as_detections(np.full((3, 20, 2), np.nan), 3, (48, 64)).prediction(0, 100.0, cfg) is None


def test_detections_that_do_not_fit_the_video_get_clear_errors(tmp_path):
    frames, p0, _ = _still_video(_pose(), frames=2)
    with pytest.raises(MotionPriorError, match="3 frames of detections for a video of 2"):
        track(frames, p0, detections=np.zeros((3, 20, 2)))
    with pytest.raises(MotionPriorError, match=r"\(T, 20, 2\)"):
        track(frames, p0, detections=np.zeros((2, 17, 2)))
    kp = Keypoints2D(np.zeros((2, 20, 2), np.float32), np.ones((2, 20), np.float32), 640, 480, 30.0, "det.json")
    with pytest.raises(MotionPriorError, match="640x480 px frames, but the video's are 200x200"):
        track(frames, p0, detections=kp)
    with pytest.raises(MotionPriorError, match="not found"):
        track(frames, p0, detections=tmp_path / "none.json")
    with pytest.raises(MotionPriorError, match="detection_sigma"):
        TrackerConfig(detection_sigma=0.0)


def test_a_confirming_detection_raises_confidence_and_a_disagreeing_one_lowers_nothing():
    from motionprior.tracker.detections import confirmed_confidence
    from motionprior.tracker.fit import Prediction
    import torch

    cfg = TrackerConfig()
    pts = torch.zeros(20, 2)
    det = pts.clone()
    det[1] += torch.tensor([3.0, 0.0])      # 1 sigma off
    det[2] += torch.tensor([60.0, 0.0])     # 20 sigmas off
    det[3] = float("nan")                   # not detected
    seen = Prediction(det, torch.full((20,), 3.0), cfg.detection_weight, cfg.detection_robust)
    conf = torch.full((20,), 0.3)
    out = confirmed_confidence(conf, pts, seen, np.full(20, 0.9, np.float32), cfg)
    assert float(out[0]) == pytest.approx(0.9)
    assert 0.8 < float(out[1]) < 0.9        # exp(-1 / 18) of 0.9
    assert float(out[2]) == pytest.approx(0.3) and float(out[3]) == pytest.approx(0.3)
    assert confirmed_confidence(conf, pts, None, np.ones(20), cfg) is conf


def test_an_openpose_folder_guides_the_tracker_like_the_same_points(tmp_path):
    import json

    from motionprior.io.keypoint_formats import OPENPOSE_BODY25

    shift = (30.0, -10.0)
    frames, p0, p1 = _still_video(_pose(1), frames=4, shift=shift)
    det = np.concatenate([p0[None], np.repeat(p1[None], 3, 0)])
    names = {f"{side}_{part}": f"{s}_{part}" for s, side in (("l", "left"), ("r", "right"))
             for part in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle")}
    for t, pts in enumerate(det):  # BODY_25 files: ears at the head point, no hands, toes at the toe
        kp = np.zeros((25, 3))
        for i, n in enumerate(OPENPOSE_BODY25):
            body = names.get(n) or {"left_ear": "head", "right_ear": "head", "left_big_toe": "l_toe",
                                    "left_small_toe": "l_toe", "right_big_toe": "r_toe",
                                    "right_small_toe": "r_toe"}.get(n)
            if body:
                kp[i] = [*pts[JOINT_INDEX[body]], 0.9]
        (tmp_path / f"v_{t:012d}_keypoints.json").write_text(json.dumps({"people": [{"pose_keypoints_2d": kp.reshape(-1).tolist()}]}))
    d = as_detections(str(tmp_path), 4, frames.shape[1:3])  # OpenPose states no frame size: not checked
    assert np.isnan(d.points[:, JOINT_INDEX["l_hand"]]).all()
    np.testing.assert_allclose(d.points[2, JOINT_INDEX["r_knee"]], p1[JOINT_INDEX["r_knee"]], atol=1e-3)
    guided = track(frames, p0, detections=str(tmp_path))
    err = np.linalg.norm(guided.points[-1] - p1, axis=-1).mean()
    assert err < 2.0, err


def test_detections_with_swapped_legs_are_relabelled_before_they_guide_the_fit():
    from motionprior.reconstruct.swaps import LIMB_GROUPS
    from motionprior.skeleton import LR_SWAP

    frames, p0, _ = _still_video(_pose(2), frames=6)
    det = np.repeat(p0[None], 6, 0).copy()
    legs = [JOINT_INDEX[n] for n in LIMB_GROUPS["legs"]]
    det[np.ix_([2, 3], legs)] = det[np.ix_([2, 3], [LR_SWAP[j] for j in legs])]
    d = as_detections(det, 6, frames.shape[1:3]).without_swaps(0.5)
    np.testing.assert_allclose(d.points, np.repeat(p0[None], 6, 0))
    fixed = track(frames, p0, detections=det)
    as_given = track(frames, p0, detections=det, detection_undo_swaps=False)
    err = lambda tr: np.linalg.norm(tr.points[2:4, legs] - p0[legs], axis=-1).max()
    assert err(fixed) < 1.0 and err(as_given) > 2 * err(fixed) + 1.0, (err(fixed), err(as_given))
