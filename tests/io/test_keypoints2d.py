"""2D keypoints: MediaPipe landmarks and JHMDB ground truth on the 20 body points."""

import json

import numpy as np
import pytest

from motionprior.errors import MotionPriorError
from motionprior.io.keypoints2d import (
    JHMDB_BODY_INDEX, JHMDB_JOINTS, JHMDB_TO_BODY, MEDIAPIPE_LANDMARKS, MEDIAPIPE_TO_BODY,
    jhmdb_to_body, load_jhmdb_joints, load_mediapipe_json, mediapipe_to_body,
)
from motionprior.skeleton import JOINT_INDEX, JOINT_NAMES

J = JOINT_INDEX
MP = {n: i for i, n in enumerate(MEDIAPIPE_LANDMARKS)}
from tests.conftest import JHMDB_CLIP as CLIP


def _landmarks(seed=0, frames=2):
    rng = np.random.default_rng(seed)
    lm = np.empty((frames, 33, 3))
    lm[..., :2] = rng.uniform(0, 300, (frames, 33, 2))
    lm[..., 2] = rng.uniform(0.2, 1.0, (frames, 33))
    return lm


def test_mapping_tables_cover_every_point():
    assert list(MEDIAPIPE_TO_BODY) == list(JOINT_NAMES)
    for name, terms in MEDIAPIPE_TO_BODY.items():
        assert abs(sum(w for _, w in terms) - 1.0) < 1e-12, name
        assert all(lm in MP for lm, _ in terms), name
    assert len(MEDIAPIPE_LANDMARKS) == 33 and len(JHMDB_JOINTS) == 15
    assert list(JHMDB_TO_BODY) == list(JHMDB_JOINTS)
    assert len(set(JHMDB_BODY_INDEX)) == 15
    for n in JHMDB_JOINTS:
        if n[:2] in ("l_", "r_"):
            assert JHMDB_TO_BODY[n] == n
    assert (JHMDB_TO_BODY["neck"], JHMDB_TO_BODY["belly"], JHMDB_TO_BODY["face"]) == ("neck", "chest", "head")


def test_mediapipe_mapping_averages_and_min_visibility():
    lm = _landmarks()
    points, conf = mediapipe_to_body(lm)
    assert points.shape == (2, 20, 2) and points.dtype == np.float32
    assert conf.shape == (2, 20) and conf.dtype == np.float32

    def mean(*names):
        return np.mean([lm[:, MP[n], :2] for n in names], axis=0)

    def vis(*names):
        return np.min([lm[:, MP[n], 2] for n in names], axis=0)

    expect = {
        "pelvis": ("left_hip", "right_hip"),
        "neck": ("left_shoulder", "right_shoulder"),
        "chest": ("left_shoulder", "right_shoulder", "left_hip", "right_hip"),
        "head": ("left_ear", "right_ear"),
        "l_hand": ("left_index", "left_pinky"),
        "r_hand": ("right_index", "right_pinky"),
        "l_toe": ("left_foot_index",), "r_toe": ("right_foot_index",),
        "l_ankle": ("left_ankle",), "r_wrist": ("right_wrist",),
        "l_shoulder": ("left_shoulder",), "r_knee": ("right_knee",),
    }
    for body, names in expect.items():
        np.testing.assert_allclose(points[:, J[body]], mean(*names), rtol=1e-6, err_msg=body)
        np.testing.assert_allclose(conf[:, J[body]], vis(*names), rtol=1e-6, err_msg=body)
    # chest is half way between neck and pelvis
    np.testing.assert_allclose(points[:, J["chest"]], 0.5 * (points[:, J["neck"]] + points[:, J["pelvis"]]), rtol=1e-5)


def test_mediapipe_left_is_persons_left():
    lm = _landmarks(1, 1)
    points, _ = mediapipe_to_body(lm)
    for side, mp in (("l", "left"), ("r", "right")):
        for part in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
            np.testing.assert_allclose(points[0, J[f"{side}_{part}"]], lm[0, MP[f"{mp}_{part}"], :2], rtol=1e-6)


def test_null_frames_give_nan_and_zero_confidence():
    lm = _landmarks(2, 3)
    points, conf = mediapipe_to_body([lm[0], None, lm[2]])
    assert np.isnan(points[1]).all() and (conf[1] == 0).all()
    assert np.isfinite(points[[0, 2]]).all() and (conf[[0, 2]] > 0).all()
    # a NaN landmark spoils only the points that use it
    lm[0, MP["left_ear"]] = np.nan
    points, conf = mediapipe_to_body(lm)
    assert np.isnan(points[0, J["head"]]).all() and conf[0, J["head"]] == 0
    assert np.isfinite(np.delete(points[0], J["head"], axis=0)).all()


def test_mediapipe_bad_shapes():
    with pytest.raises(MotionPriorError, match=r"\(T, 33, 3\)"):
        mediapipe_to_body(np.zeros((2, 17, 3)))
    with pytest.raises(MotionPriorError, match="frame 1"):
        mediapipe_to_body([np.zeros((33, 3)), np.zeros((33, 2))])


def _write_mp(tmp_path, **changes):
    frames = [_landmarks(3, 1)[0].tolist(), None]
    data = {"NOTE": "test", "video": "x.mp4", "width": 320, "height": 240, "fps": 30.0, "n_frames": 2,
            "landmark_names": list(MEDIAPIPE_LANDMARKS), "frames": frames}
    data.update(changes)
    path = tmp_path / "x.mediapipe_pose_full.json"
    path.write_text(json.dumps(data))
    return path


def test_load_mediapipe_json_synthetic(tmp_path):
    kp = load_mediapipe_json(_write_mp(tmp_path))
    assert kp.points.shape == (2, 20, 2) and kp.confidence.shape == (2, 20)
    assert (kp.width, kp.height, kp.fps, kp.video) == (320, 240, 30.0, "x.mp4")
    assert kp.image_size == (240, 320) and kp.num_frames == 2
    assert np.isnan(kp.points[1]).all() and (kp.confidence[1] == 0).all()
    assert not kp.points.flags.writeable


@pytest.mark.parametrize("changes, message", [
    ({"width": 0}, "'width' must be a positive integer"),
    ({"fps": "fast"}, "'fps' must be a positive number"),
    ({"n_frames": 5}, "'n_frames' says 5 but 'frames' holds 2"),
    ({"frames": [[[1, 2, 3]] * 17, None]}, "frame 0: expected null or 33"),
    ({"landmark_names": ["nose"]}, "landmark_names"),
    ({"frames": "none"}, "'frames' must be a list"),
])
def test_load_mediapipe_json_errors_name_the_file(tmp_path, changes, message):
    path = _write_mp(tmp_path, **changes)
    with pytest.raises(MotionPriorError, match=message) as err:
        load_mediapipe_json(path)
    assert str(path) in str(err.value)


def test_load_mediapipe_json_missing_and_bad_json(tmp_path):
    with pytest.raises(MotionPriorError, match="no such file"):
        load_mediapipe_json(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(MotionPriorError, match="not valid JSON"):
        load_mediapipe_json(bad)
    arr = tmp_path / "arr.json"
    arr.write_text("[]")
    with pytest.raises(MotionPriorError, match="expected a JSON object"):
        load_mediapipe_json(arr)


def test_jhmdb_to_body_places_columns():
    gt = np.arange(2 * 15 * 2, dtype=np.float32).reshape(2, 15, 2)
    body = jhmdb_to_body(gt)
    np.testing.assert_array_equal(body[:, J["l_wrist"]], gt[:, JHMDB_JOINTS.index("l_wrist")])
    np.testing.assert_array_equal(body[:, J["chest"]], gt[:, JHMDB_JOINTS.index("belly")])
    for name in ("pelvis", "l_hand", "r_hand", "l_toe", "r_toe"):
        assert np.isnan(body[:, J[name]]).all()
    with pytest.raises(MotionPriorError, match=r"\(T, 15, 2\)"):
        jhmdb_to_body(np.zeros((2, 14, 2)))


def test_load_jhmdb_errors(tmp_path):
    with pytest.raises(MotionPriorError, match="neither joint_positions.yaml"):
        load_jhmdb_joints(tmp_path)
    with pytest.raises(MotionPriorError, match="no such file"):
        load_jhmdb_joints(tmp_path / "joint_positions.yaml")
    bad = tmp_path / "joint_positions.yaml"
    bad.write_text("%YAML:1.0\nnumFrames: 2\nframe_1: 3\n")
    with pytest.raises(MotionPriorError, match="frame_1' must be a 2 x 15 matrix"):
        load_jhmdb_joints(bad)


def test_real_mediapipe_json(jhmdb_clip):
    folder = jhmdb_clip
    kp = load_mediapipe_json(folder / "pseudo_labels" / f"{CLIP}.mediapipe_pose_full.json")
    assert kp.points.shape == (40, 20, 2) and (kp.width, kp.height, kp.fps) == (320, 240, 30.0)
    assert np.isfinite(kp.points).all()  # a person in all 40 frames
    assert ((kp.confidence >= 0) & (kp.confidence <= 1)).all()
    p = kp.points
    # upright and facing the camera: head above pelvis above ankles, her left on the image right
    assert (p[:, J["head"], 1] < p[:, J["pelvis"], 1]).all()
    assert (p[:, J["pelvis"], 1] < p[:, J["l_ankle"], 1]).all()
    assert (p[:, J["l_shoulder"], 0] > p[:, J["r_shoulder"], 0]).all()
    assert (p[:, J["l_hip"], 0] > p[:, J["r_hip"], 0]).all()


def test_real_mediapipe_null_frames(shared_data):
    path = shared_data / "video" / "sports2d_demo" / "pseudo_labels" / "demo.mediapipe_pose_full.json"
    if not path.is_file():
        pytest.skip(f"{path} is missing")
    kp = load_mediapipe_json(path)
    raw = json.loads(path.read_text())["frames"]
    null = np.array([f is None for f in raw])
    assert null.any()
    assert np.isnan(kp.points[null]).all() and (kp.confidence[null] == 0).all()
    assert np.isfinite(kp.points[~null]).all()


def test_real_jhmdb_yaml_and_mat_agree(jhmdb_clip):
    folder = jhmdb_clip
    gt = load_jhmdb_joints(folder / "joint_positions.yaml")
    assert gt.shape == (40, 15, 2) and gt.dtype == np.float32
    np.testing.assert_array_equal(load_jhmdb_joints(folder), gt)  # the folder picks the YAML
    pytest.importorskip("scipy", reason="reading joint_positions.mat needs scipy")
    np.testing.assert_allclose(load_jhmdb_joints(folder / "joint_positions.mat"), gt, atol=1e-3)


def test_real_jhmdb_lands_on_the_body(jhmdb_clip):
    gt = load_jhmdb_joints(jhmdb_clip)
    u, v = gt[..., 0], gt[..., 1]
    assert (u >= 0).all() and (u <= 320).all() and (v >= 0).all() and (v <= 240).all()
    j = {n: i for i, n in enumerate(JHMDB_JOINTS)}
    # frame 0: she stands at the image's right (the camera then pans), facing the camera
    assert u[0].mean() > 250
    assert (v[:, j["face"]] < v[:, j["neck"]]).all()
    assert (v[:, j["neck"]] < v[:, j["belly"]]).all()
    assert (u[:, j["l_shoulder"]] > u[:, j["r_shoulder"]]).all()
    # the GT's left leg is misplaced in frames 1-3 (l_hip ~50 px up, at the chest), so by median
    med = np.median(v, axis=0)
    assert med[j["belly"]] < min(med[j["l_hip"]], med[j["r_hip"]])
    assert med[j["l_hip"]] < med[j["l_knee"]] < med[j["l_ankle"]]
    assert (v[:, j["r_hip"]] < v[:, j["r_knee"]]).all() and (v[:, j["r_knee"]] < v[:, j["r_ankle"]]).all()
    height = np.median(v[:, [j["l_ankle"], j["r_ankle"]]].mean(1) - v[:, j["face"]])
    assert 110 < height < 160  # ~135 px tall, as SOURCE.txt says


def test_real_jhmdb_and_mediapipe_agree(jhmdb_clip):
    folder = jhmdb_clip
    gt = load_jhmdb_joints(folder)
    kp = load_mediapipe_json(folder / "pseudo_labels" / f"{CLIP}.mediapipe_pose_full.json")
    dist = np.linalg.norm(kp.points[:, list(JHMDB_BODY_INDEX)] - gt, axis=-1)  # (40, 15) px
    assert np.median(dist) < 15
    # every joint but the ball-occluded left wrist agrees to a median under 20 px
    per_joint = dict(zip(JHMDB_JOINTS, np.median(dist, axis=0)))
    assert all(d < 20 for n, d in per_joint.items() if n != "l_wrist"), per_joint
    # same result through jhmdb_to_body
    body = jhmdb_to_body(gt)
    idx = list(JHMDB_BODY_INDEX)
    np.testing.assert_allclose(np.linalg.norm(kp.points[:, idx] - body[:, idx], axis=-1), dist)


def test_points_json_round_trips_a_track_and_tells_the_formats_apart(tmp_path):
    from motionprior.io.keypoints2d import load_keypoints_json, load_points_json
    from motionprior.synth import generate_motion
    from motionprior.synth.video import render_video
    from motionprior.tracker import track

    vid = render_video(generate_motion("idle", num_frames=3, rng=np.random.default_rng(0)), image_size=(120, 100),
                       body_height_px=90)
    tr = track(vid.frames, vid.points2d[0])
    kp = load_keypoints_json(tr.save(tmp_path / "track.json"))
    assert (kp.height, kp.width) == (120, 100) and kp.num_frames == 3
    assert np.allclose(kp.points, tr.points, atol=1e-3) and np.allclose(kp.confidence, tr.confidence, atol=1e-3)
    # detections.json of `motionprior detect`: null for an undetected point, rows by frame index
    doc = {"joint_names": list(JOINT_NAMES), "image_size": [48, 64], "fps": 25.0,
           "frames": [{"frame": 2, "points": [None] + [[1.0, 2.0]] * 19, "confidence": [0.0] + [0.9] * 19}]}
    (tmp_path / "det.json").write_text(json.dumps(doc))
    det = load_points_json(tmp_path / "det.json")
    assert det.num_frames == 3 and np.isnan(det.points[:2]).all() and np.isnan(det.points[2, 0]).all()
    assert det.confidence[2, 1] == pytest.approx(0.9) and det.confidence[2, 0] == 0
    lm = _landmarks(frames=1)
    mp_doc = {"width": 300, "height": 300, "fps": 30.0, "n_frames": 1, "frames": lm.tolist()}
    (tmp_path / "mp.json").write_text(json.dumps(mp_doc))
    assert load_keypoints_json(tmp_path / "mp.json").num_frames == 1
    doc["joint_names"] = ["pelvis"]
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(MotionPriorError, match="bad.json.*joint_names"):
        load_keypoints_json(tmp_path / "bad.json")
