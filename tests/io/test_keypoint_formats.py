"""Keypoint files (COCO, AlphaPose, MMPose, OpenPose, VideoPose3D) onto the body points, and the person followed."""

import json

import numpy as np
import pytest

from motionprior import JOINT_NAMES, MotionPriorError
from motionprior.io.keypoint_formats import (COCO_KEYPOINTS, OPENPOSE_BODY25, OPENPOSE_COCO18, coco_to_body,
                                             load_keypoints, openpose_to_body)
from motionprior.io.keypoint_layouts import COCO_WHOLEBODY_KEYPOINTS, HALPE26_KEYPOINTS, LAYOUTS
from motionprior.io.keypoints2d import points_json
from tests.io.test_keypoint_layouts import layout_from_body

J = {n: i for i, n in enumerate(JOINT_NAMES)}


def _body(T=3, seed=0):
    """Body points ``(T, 20, 2)``: distinct values, moving a few pixels per frame."""
    rng = np.random.default_rng(seed)
    return rng.uniform(50, 300, (1, 20, 2)) + rng.normal(0, 3, (T, 20, 2)) + np.arange(T)[:, None, None] * [4.0, 1.0]


def _coco_from(pts, conf=0.9):
    side = {"left": "l", "right": "r"}
    kp = np.zeros((len(pts), 17, 3))
    kp[..., 2] = conf
    for i, n in enumerate(COCO_KEYPOINTS):
        if n == "nose" or n.endswith("_eye"):
            kp[:, i, :2] = pts[:, J["head"]] + 3.0
        elif n.endswith("_ear"):
            kp[:, i, :2] = pts[:, J["head"]] + (5.0 if n.startswith("left") else -5.0)
        else:
            s, part = n.split("_", 1)
            kp[:, i, :2] = pts[:, J[f"{side[s]}_{part}"]]
    return kp


def test_coco_keypoints_map_onto_the_body_points():
    pts = _body()
    body, conf = coco_to_body(_coco_from(pts))
    for name in ("l_shoulder", "r_elbow", "l_wrist", "r_hip", "l_knee", "r_ankle"):
        np.testing.assert_allclose(body[:, J[name]], pts[:, J[name]], atol=1e-4)
    np.testing.assert_allclose(body[:, J["pelvis"]], 0.5 * (pts[:, J["l_hip"]] + pts[:, J["r_hip"]]), atol=1e-4)
    np.testing.assert_allclose(body[:, J["neck"]], 0.5 * (pts[:, J["l_shoulder"]] + pts[:, J["r_shoulder"]]), atol=1e-4)
    np.testing.assert_allclose(body[:, J["head"]], pts[:, J["head"]], atol=1e-4)   # the ears' midpoint
    for name in ("l_hand", "r_hand", "l_toe", "r_toe"):                              # COCO has none
        assert np.isnan(body[:, J[name]]).all() and (conf[:, J[name]] == 0).all()
    assert np.allclose(conf[:, J["l_knee"]], 0.9)


def test_a_missing_keypoint_removes_only_the_points_built_from_it():
    kp = _coco_from(_body(T=1))
    kp[0, COCO_KEYPOINTS.index("left_hip")] = np.nan
    body, conf = coco_to_body(kp)
    lost = {n for n in JOINT_NAMES if np.isnan(body[0, J[n]]).any()}
    assert lost == {"l_hip", "pelvis", "chest", "l_hand", "r_hand", "l_toe", "r_toe"}
    assert conf[0, J["pelvis"]] == 0 and conf[0, J["r_hip"]] > 0


def test_openpose_body25_has_toes_and_treats_zero_confidence_as_missing():
    pts = _body(T=2)
    coco = _coco_from(pts)
    kp = np.zeros((2, 25, 3))
    for i, n in enumerate(OPENPOSE_BODY25):
        if n in COCO_KEYPOINTS:
            kp[:, i] = coco[:, COCO_KEYPOINTS.index(n)]
    s = {"left": "l", "right": "r"}
    for side in ("left", "right"):
        kp[:, OPENPOSE_BODY25.index(f"{side}_big_toe")] = np.c_[pts[:, J[f"{s[side]}_toe"]] + [2, 0], [0.8, 0.8]]
        kp[:, OPENPOSE_BODY25.index(f"{side}_small_toe")] = np.c_[pts[:, J[f"{s[side]}_toe"]] - [2, 0], [0.7, 0.7]]
    kp[1, OPENPOSE_BODY25.index("right_wrist")] = [0, 0, 0]                      # not detected
    body, conf = openpose_to_body(kp)
    np.testing.assert_allclose(body[:, J["l_toe"]], pts[:, J["l_toe"]], atol=1e-4)
    assert np.allclose(conf[:, J["l_toe"]], 0.7)                                 # the less sure toe
    assert np.isnan(body[1, J["r_wrist"]]).all() and np.isfinite(body[0, J["r_wrist"]]).all()
    coco18 = kp[:, [OPENPOSE_BODY25.index(n) for n in OPENPOSE_COCO18]]
    body18, _ = openpose_to_body(coco18)
    np.testing.assert_allclose(body18[:, J["l_knee"]], body[:, J["l_knee"]])
    assert np.isnan(body18[:, J["l_toe"]]).all()


def test_bad_keypoint_arrays_are_refused():
    with pytest.raises(MotionPriorError, match=r"\(T, L, 2\) or \(T, L, 3\).*got \(4, 18, 3\)"):
        coco_to_body(np.zeros((4, 18, 3)))
    with pytest.raises(MotionPriorError, match="L in \\[18, 25, 60, 67\\]"):
        openpose_to_body(np.zeros((2, 17, 3)))


def _results(pts, decoy_shift=300.0, first_id=1):
    """A COCO results list for frames ``pts``: the person, and a more confident decoy from frame 1 on."""
    coco = _coco_from(pts)
    rows = []
    for t, k in enumerate(coco):
        rows.append({"image_id": first_id + t, "category_id": 1, "keypoints": k.reshape(-1).tolist(), "score": 0.8})
        if t > 0:  # another person, surer, but far from the one followed
            d = k.copy()
            d[:, 0] += decoy_shift
            rows.append({"image_id": first_id + t, "category_id": 1, "keypoints": d.reshape(-1).tolist(), "score": 0.99})
    return rows


def test_coco_results_file_follows_one_person(tmp_path):
    pts = _body(T=4)
    p = tmp_path / "res.json"
    rows = _results(pts)
    rows = [r for r in rows if not (r["image_id"] == 3 and r["score"] == 0.8)]  # frame 2: only the decoy
    p.write_text(json.dumps(rows))
    kp = load_keypoints(p, fps=25)
    assert kp.points.shape == (4, 20, 2) and kp.fps == 25.0 and kp.image_size is None
    for t in (0, 1, 3):
        np.testing.assert_allclose(kp.points[t, J["l_knee"]], pts[t, J["l_knee"]], atol=1e-4)
    # where the person followed is missing, the frame is empty: nobody else is taken in their place
    assert np.isnan(kp.points[2]).all() and (kp.confidence[2] == 0).all()


def test_a_box_picks_another_person_and_follows_them_both_ways(tmp_path):
    pts = _body(T=5)
    p = tmp_path / "res.json"
    p.write_text(json.dumps(_results(pts, decoy_shift=300.0)))   # the decoy is there from frame 1 on
    kp = load_keypoints(p, box=(pts[2, :, 0].min() + 290, 0, pts[2, :, 0].max() + 310, 400), frame=2)
    assert np.isnan(kp.points[0]).all()                          # frame 0 holds only the other person
    for t in range(1, 5):
        np.testing.assert_allclose(kp.points[t, J["l_knee"]], pts[t, J["l_knee"]] + [300.0, 0.0], atol=1e-4)
    default = load_keypoints(p)
    np.testing.assert_allclose(default.points[4, J["l_knee"]], pts[4, J["l_knee"]], atol=1e-4)
    with pytest.raises(MotionPriorError, match="no person of frame 2 has a keypoint inside"):
        load_keypoints(p, box=(0, 0, 5, 5), frame=2)
    with pytest.raises(MotionPriorError, match="x1 > x0"):
        load_keypoints(p, box=(10, 0, 5, 5))
    with pytest.raises(MotionPriorError, match="frame 9 is outside"):
        load_keypoints(p, box=(0, 0, 500, 500), frame=9)


def test_coco_first_image_id_places_the_frames(tmp_path):
    pts = _body(T=2)
    p = tmp_path / "res.json"
    p.write_text(json.dumps(_results(pts, first_id=5)))
    kp = load_keypoints(p, first_image_id=3)
    assert kp.num_frames == 4 and np.isnan(kp.points[:2]).all()
    np.testing.assert_allclose(kp.points[2, J["r_hip"]], pts[0, J["r_hip"]], atol=1e-4)
    with pytest.raises(MotionPriorError, match="before first_image_id=6"):
        load_keypoints(p, first_image_id=6)


def test_coco_annotation_file_reads_flags_and_image_size(tmp_path):
    pts = _body(T=2)
    k = _coco_from(pts)
    k[..., 2] = 2.0
    k[1, COCO_KEYPOINTS.index("left_ankle")] = [0, 0, 0]               # not labelled
    doc = {"images": [{"id": 10, "width": 640, "height": 480}, {"id": 11, "width": 640, "height": 480}],
           "annotations": [{"image_id": 10 + t, "keypoints": k[t].reshape(-1).tolist()} for t in range(2)]}
    p = tmp_path / "ann.json"
    p.write_text(json.dumps(doc))
    kp = load_keypoints(p)
    assert kp.image_size == (480, 640)
    assert kp.confidence[0, J["l_ankle"]] == 1.0 and kp.confidence[1, J["l_ankle"]] == 0.0
    assert np.isnan(kp.points[1, J["l_ankle"]]).all()
    with pytest.raises(MotionPriorError, match="640x480 px, but image_size says 320x240"):
        load_keypoints(p, image_size=(240, 320))


def test_openpose_folder_orders_frames_by_file_number(tmp_path):
    pts = _body(T=3)
    coco = _coco_from(pts)
    for t in (2, 0, 1):
        kp = np.zeros((25, 3))
        for i, n in enumerate(OPENPOSE_BODY25):
            if n in COCO_KEYPOINTS:
                kp[i] = coco[t, COCO_KEYPOINTS.index(n)]
        people = [] if t == 1 else [{"pose_keypoints_2d": kp.reshape(-1).tolist()}]
        (tmp_path / f"clip_{t + 100:012d}_keypoints.json").write_text(json.dumps({"version": 1.3, "people": people}))
    kp = load_keypoints(tmp_path, fps=30)
    assert kp.num_frames == 3 and np.isnan(kp.points[1]).all()
    np.testing.assert_allclose(kp.points[2, J["l_elbow"]], pts[2, J["l_elbow"]], atol=1e-4)
    one = load_keypoints(tmp_path / f"clip_{100:012d}_keypoints.json")
    np.testing.assert_allclose(one.points[0], kp.points[0])


def test_openpose_person_ids_are_track_ids_where_tracked():
    from pathlib import Path

    from motionprior.io.keypoint_readers import openpose_people

    pose = {"pose_keypoints_2d": [1.0] * 75}
    docs = [{"people": [dict(pose, person_id=[-1]), dict(pose, person_id=[4]), dict(pose, person_id=2.5), pose]}]
    people, count = openpose_people([Path("a_000000000000_keypoints.json")], docs)
    assert count == 67 and [c[2] for c in people[0]] == [None, 4, None, None]


def test_motionprior_files_still_load_and_must_agree(tmp_path):
    p = tmp_path / "det.json"
    p.write_text(json.dumps(points_json(np.full((2, 20, 2), 9.0), np.ones((2, 20)), [0, 1], (48, 64), 30.0)))
    kp = load_keypoints(p)
    assert kp.image_size == (48, 64) and kp.fps == 30.0
    with pytest.raises(MotionPriorError, match="says 30 frames/s, but fps says 25"):
        load_keypoints(p, fps=25)
    with pytest.raises(MotionPriorError, match="holds one person per frame"):
        load_keypoints(p, box=(0, 0, 10, 10))


@pytest.mark.parametrize("content, match", [
    ('{"foo": 1}', "not a keypoints file this reads.*COCO.*OpenPose.*got an object with keys \\['foo'\\]"),
    ('"text"', "got a JSON str"),
    ('[{"image_id": 0, "keypoints": [1, 2]}]', "17, 26, 133 or 136 points; got \\(2,\\) values"),
    ('[{"keypoints": []}]', "entry 0: expected"),
    ('{"people": [{"face": []}]}', "no 'pose_keypoints_2d'"),
    ("not json", "not valid JSON"),
])
def test_bad_keypoint_files_get_clear_errors(tmp_path, content, match):
    p = tmp_path / "k.json"
    p.write_text(content)
    with pytest.raises(MotionPriorError, match=match):
        load_keypoints(p)


def test_missing_paths_and_empty_folders_are_refused(tmp_path):
    with pytest.raises(MotionPriorError, match="no such file or folder"):
        load_keypoints(tmp_path / "nope.json")
    with pytest.raises(MotionPriorError, match="found none"):
        load_keypoints(tmp_path)
    with pytest.raises(MotionPriorError, match="fps must be a positive number"):
        load_keypoints(tmp_path, fps=-1)


def test_load_people_follows_everyone_and_drops_the_briefly_seen(tmp_path):
    from motionprior.io.keypoint_formats import load_people

    pts = _body(T=14, seed=3)
    rows = []
    for t, k in enumerate(_coco_from(pts)):
        rows.append({"image_id": t, "keypoints": k.reshape(-1).tolist(), "score": 0.9})
        if t >= 2:  # a second person from frame 2 on, 300 px to the right
            d = k.copy()
            d[:, 0] += 300.0
            rows.append({"image_id": t, "keypoints": d.reshape(-1).tolist(), "score": 0.7})
        if t in (5, 6):  # someone passing far below, for two frames
            d = k.copy()
            d[:, 1] += 900.0
            rows.append({"image_id": t, "keypoints": d.reshape(-1).tolist(), "score": 0.99})
    p = tmp_path / "res.json"
    p.write_text(json.dumps(rows))
    people = load_people(p, fps=30, min_frames=3)
    assert len(people) == 2 and all(k.num_frames == 14 for k in people)
    first, second = people
    np.testing.assert_allclose(first.points[:, J["l_knee"]], pts[:, J["l_knee"]], atol=1e-4)
    assert np.isnan(second.points[:2]).all()
    np.testing.assert_allclose(second.points[2:, J["r_ankle"]], pts[2:, J["r_ankle"]] + [300.0, 0.0], atol=1e-4)
    assert len(load_people(p, min_frames=1)) == 3
    with pytest.raises(MotionPriorError, match="min_frames must be a positive integer"):
        load_people(p, min_frames=0)


def test_alphapose_results_name_frames_by_file_and_read_halpe26(tmp_path):

    pts = _body(T=3)
    kp = layout_from_body(pts, HALPE26_KEYPOINTS)
    rows = [{"image_id": f"{t + 4}.jpg", "category_id": 1, "keypoints": kp[t].reshape(-1).tolist(), "score": 2.1,
             "box": [0, 0, 10, 10], "idx": 1} for t in (2, 0)]          # no entry for "5.jpg"
    p = tmp_path / "alphapose-results.json"
    p.write_text(json.dumps(rows))
    got = load_keypoints(p)                  # "<t>.jpg" is video frame t: AlphaPose leaves out frames with nobody
    assert got.num_frames == 7 and np.isnan(got.points[[0, 1, 2, 3, 5]]).all()
    np.testing.assert_allclose(got.points[6, J["l_toe"]], pts[2, J["l_toe"]], atol=1e-4)   # Halpe has toes
    assert np.isnan(got.points[4, J["l_hand"]]).all() and np.isfinite(got.points[4, J["l_knee"]]).all()
    assert load_keypoints(p, first_image_id=4).num_frames == 3
    for r in rows:                           # other names: from the smallest number, as for COCO ids
        r["image_id"] = f"img_{r['image_id']}"
    p.write_text(json.dumps(rows))
    assert load_keypoints(p).num_frames == 3
    p.write_text(json.dumps([{"image_id": "frame.jpg", "keypoints": kp[0].reshape(-1).tolist()}]))
    with pytest.raises(MotionPriorError, match="holds no frame number"):
        load_keypoints(p)
    p.write_text(json.dumps([{"image_id": 0, "keypoints": kp[0].reshape(-1).tolist()},
                             {"image_id": 1, "keypoints": _coco_from(pts)[1].reshape(-1).tolist()}]))
    with pytest.raises(MotionPriorError, match=r"mix keypoint counts \[17, 26\]"):
        load_keypoints(p)


def test_mmpose_predictions_of_a_video_and_of_an_image(tmp_path):

    pts = _body(T=3)
    kp = layout_from_body(pts, COCO_WHOLEBODY_KEYPOINTS, conf=0.8)
    frames = [{"frame_id": t + 1, "instances": [
        {"keypoints": kp[t, :, :2].tolist(), "keypoint_scores": kp[t, :, 2].tolist(), "bbox": [[0, 0, 9, 9]],
         "bbox_score": 0.9}]} for t in range(3)]
    frames[1]["instances"] = []                                          # nobody in the second frame
    p = tmp_path / "results_clip.json"
    p.write_text(json.dumps({"meta_info": {"dataset_name": "coco_wholebody"}, "instance_info": frames}))
    got = load_keypoints(p, fps=30)
    assert got.num_frames == 3 and np.isnan(got.points[1]).all()
    np.testing.assert_allclose(got.points[2, J["r_hand"]], pts[2, J["r_hand"]], atol=1e-4)   # WholeBody has hands
    assert np.allclose(got.confidence[0, J["r_hand"]], 0.8)
    p.write_text(json.dumps(frames[:1]))                                 # the older demo: a bare list
    np.testing.assert_allclose(load_keypoints(p).points[0], got.points[0])
    p.write_text(json.dumps({"instance_info": frames[0]["instances"]}))  # one image
    assert load_keypoints(p).num_frames == 1
    frames[0]["instances"][0]["keypoint_scores"] = [0.5]
    p.write_text(json.dumps(frames))
    with pytest.raises(MotionPriorError, match=r"frame_id 1, instance 0: keypoints must be \[\[u, v\], \.\.\.\]"):
        load_keypoints(p)


def test_openpose_hands_are_read_when_written(tmp_path):

    pts = _body(T=1)
    kp = layout_from_body(pts, LAYOUTS["body25_hands"])[0]
    person = {"pose_keypoints_2d": kp[:25].reshape(-1).tolist(), "hand_left_keypoints_2d": kp[25:46].reshape(-1).tolist(),
              "hand_right_keypoints_2d": kp[46:].reshape(-1).tolist()}
    p = tmp_path / "clip_000000000000_keypoints.json"
    p.write_text(json.dumps({"people": [person]}))
    np.testing.assert_allclose(load_keypoints(p).points[0, J["l_hand"]], pts[0, J["l_hand"]], atol=1e-4)
    person["hand_left_keypoints_2d"] = [1.0, 2.0]
    p.write_text(json.dumps({"people": [person]}))
    with pytest.raises(MotionPriorError, match="hand_left_keypoints_2d: keypoints must be a flat list"):
        load_keypoints(p)


def test_videopose3d_dataset_file_picks_its_video(tmp_path):
    pts = _body(T=4)
    coco = _coco_from(pts)[..., :2].astype(np.float32)
    p = tmp_path / "data_2d_custom_myvideos.npz"
    meta = {"layout_name": "coco", "num_joints": 17, "video_metadata": {"a.mp4": {"w": 640, "h": 480},
                                                                        "b.mp4": {"w": 320, "h": 240}}}
    np.savez_compressed(p, positions_2d={"a.mp4": {"custom": [coco]}, "b.mp4": {"custom": [coco + 1]}}, metadata=meta)
    with pytest.raises(MotionPriorError, match=r"holds 2 videos \['a.mp4', 'b.mp4'\]; name one with entry="):
        load_keypoints(p)
    got = load_keypoints(p, entry="b.mp4", fps=50)
    assert got.image_size == (240, 320) and got.num_frames == 4 and np.all(got.confidence[:, J["l_knee"]] == 1)
    np.testing.assert_allclose(got.points[:, J["l_knee"]], pts[:, J["l_knee"]] + 1, atol=1e-3)
    with pytest.raises(MotionPriorError, match="no video 'c.mp4'"):
        load_keypoints(p, entry="c.mp4")
    with pytest.raises(MotionPriorError, match="entry names a video of a VideoPose3D"):
        load_keypoints(tmp_path / "x.json", entry="a.mp4")
    np.savez_compressed(p, positions_2d={"a": {"custom": [coco]}}, metadata={"layout_name": "mpii"})
    with pytest.raises(MotionPriorError, match="layout 'mpii'.*'coco' and 'h36m' layouts"):
        load_keypoints(p)
    np.savez_compressed(p, positions_2d={"a": {"custom": coco}})
    with pytest.raises(MotionPriorError, match=r"positions_2d\['a'\]\['custom'\] must be a list of keypoint arrays"):
        load_keypoints(p)


def test_videopose3d_human36m_file_names_subject_action_camera(tmp_path):
    from motionprior.io.keypoint_layouts import H36M_KEYPOINTS

    pts = _body(T=5, seed=2)
    h36m = layout_from_body(pts, H36M_KEYPOINTS)[..., :2].astype(np.float32)
    h36m[:, H36M_KEYPOINTS.index("nose")] = pts[:, J["head"]] + [0.0, 6.0]
    h36m[:, H36M_KEYPOINTS.index("head_top")] = pts[:, J["head"]] - [0.0, 6.0]
    p = tmp_path / "data_2d_h36m_cpn_ft_h36m_dbb.npz"
    positions = {"S9": {"Walking 1": [h36m, h36m + 2], "Eating": [h36m - 2, h36m + 4]}}
    np.savez_compressed(p, positions_2d=positions, metadata={"layout_name": "h36m", "num_joints": 17})
    with pytest.raises(MotionPriorError, match=r"holds 4 videos \['S9/Eating/0', 'S9/Eating/1', 'S9/Walking 1/0'"):
        load_keypoints(p)
    got = load_keypoints(p, entry="S9/Walking 1/1")
    assert got.num_frames == 5 and got.image_size is None
    body = [n for n in JOINT_NAMES if not n.endswith(("_hand", "_toe")) and n not in ("pelvis", "chest", "neck")]
    np.testing.assert_allclose(got.points[:, [J[n] for n in body]], pts[:, [J[n] for n in body]] + 2, atol=1e-3)
    assert np.isnan(got.points[:, [J["l_hand"], J["r_toe"]]]).all()


def test_detectron2_video_file_follows_the_person(tmp_path):
    pts = _body(T=3)
    coco = _coco_from(pts)
    boxes, keypoints = np.empty((3, 2), object), np.empty((3, 2), object)
    for t in range(3):
        boxes[t, 0], keypoints[t, 0] = [], []
        if t == 1:
            boxes[t, 1], keypoints[t, 1] = [], []                         # nobody detected
            continue
        k = np.stack([coco[t, :, 0], coco[t, :, 1], np.zeros(17), np.full(17, 0.03)])   # x, y, logit, prob
        decoy = k.copy()
        decoy[0] += 400.0
        boxes[t, 1] = np.array([[0, 0, 9, 9, 0.8], [0, 0, 9, 9, 0.99]])
        keypoints[t, 1] = np.stack([k, decoy])
    p = tmp_path / "clip.mp4.npz"
    np.savez_compressed(p, boxes=boxes, segments=[None] * 3, keypoints=keypoints, metadata={"w": 640, "h": 480})
    got = load_keypoints(p, box=(pts[0, :, 0].min() - 1, 0, pts[0, :, 0].max() + 1, 1000), frame=0)
    assert got.image_size == (480, 640) and np.isnan(got.points[1]).all()
    np.testing.assert_allclose(got.points[[0, 2], J["r_wrist"]], pts[[0, 2], J["r_wrist"]], atol=1e-4)
    assert np.all(got.confidence[[0, 2], J["r_wrist"]] == 1.0)           # the heatmap peaks are not probabilities
    default = load_keypoints(p)                                          # the surer box: the decoy
    np.testing.assert_allclose(default.points[0, J["r_wrist"]], pts[0, J["r_wrist"]] + [400, 0], atol=1e-4)
    np.savez(p, foo=np.zeros(3))
    with pytest.raises(MotionPriorError, match=r"not a VideoPose3D keypoints file.*\['foo'\]"):
        load_keypoints(p)


def test_detector_track_ids_are_followed_where_the_file_has_them(tmp_path):
    from motionprior.io.keypoint_formats import load_people

    pts = _body(T=12, seed=5)
    kp = _coco_from(pts)
    rows = []
    for t in range(12):   # A walks right, B left; they cross at frame 5, where A is not detected
        for pid, shift in ((2, 200.0 - 20.0 * t), (1, 20.0 * t)):
            if pid == 1 and t == 5:
                continue
            k = kp[t].copy()
            k[:, 0] += shift
            rows.append({"image_id": f"{t}.jpg", "keypoints": k.reshape(-1).tolist(), "score": 0.8 + 0.1 / pid, "idx": pid})
    p = tmp_path / "alphapose-results.json"
    p.write_text(json.dumps(rows))
    got = load_keypoints(p)                    # frame 0's most confident, A...
    np.testing.assert_allclose(got.points[8, J["l_knee"]], pts[8, J["l_knee"]] + [160.0, 0.0], atol=1e-4)
    assert np.isnan(got.points[5]).all()       # ...and A's id is followed through the crossing
    nearest = load_keypoints(p, track_ids=False)     # by distance, B is taken where A was missed
    np.testing.assert_allclose(nearest.points[8, J["l_knee"]], pts[8, J["l_knee"]] + [40.0, 0.0], atol=1e-4)
    b, a = load_people(p)                      # the most frames first
    assert np.isfinite(b.points[:, J["pelvis"]]).all() and np.isnan(a.points[5]).all()
    np.testing.assert_allclose(b.points[11, J["r_ankle"]], pts[11, J["r_ankle"]] + [-20.0, 0.0], atol=1e-4)
    for r in rows:                             # ids that repeat within a frame are not track ids
        r["idx"] = 0
    p.write_text(json.dumps(rows))
    np.testing.assert_allclose(load_keypoints(p).points[8], nearest.points[8])


def test_numpy_arrays_are_read_in_the_layout_named(tmp_path):
    from motionprior.io.keypoint_layouts import H36M_KEYPOINTS

    pts = _body(T=4, seed=6)
    h36m = layout_from_body(pts, H36M_KEYPOINTS, conf=0.7)
    h36m[:, H36M_KEYPOINTS.index("nose"), :2] = pts[:, J["head"]]
    h36m[:, H36M_KEYPOINTS.index("head_top"), :2] = pts[:, J["head"]]
    h36m[2, H36M_KEYPOINTS.index("left_knee"), 2] = 0.0                 # confidence 0: missing
    p = tmp_path / "pose2d.npy"
    np.save(p, h36m)
    with pytest.raises(MotionPriorError, match="COCO's or Human3.6M's order; say which with layout="):
        load_keypoints(p)
    got = load_keypoints(p, layout="h36m", fps=50)
    np.testing.assert_allclose(got.points[:, J["r_elbow"]], pts[:, J["r_elbow"]], atol=1e-4)
    np.testing.assert_allclose(got.points[:, J["head"]], pts[:, J["head"]], atol=1e-4)
    assert np.isnan(got.points[2, J["l_knee"]]).all() and np.isfinite(got.points[1, J["l_knee"]]).all()
    assert np.allclose(got.confidence[0, J["r_elbow"]], 0.7) and got.fps == 50.0
    as_coco = load_keypoints(p, layout="coco")          # the same array read as COCO: other points
    assert not np.allclose(as_coco.points[0, J["r_elbow"]], pts[0, J["r_elbow"]], atol=1.0)
    halpe = layout_from_body(pts, HALPE26_KEYPOINTS)[..., :2]           # 26: one layout, no confidence
    np.save(p, halpe)
    np.testing.assert_allclose(load_keypoints(p).points[:, J["l_toe"]], pts[:, J["l_toe"]], atol=1e-4)
    with pytest.raises(MotionPriorError, match="layout 'coco' has 17 keypoints; the array has 26"):
        load_keypoints(p, layout="coco")
    np.save(p, np.zeros((4, 21, 2)))
    with pytest.raises(MotionPriorError, match="no layout has 21 keypoints"):
        load_keypoints(p)
    np.save(p, np.zeros((4, 26)))
    with pytest.raises(MotionPriorError, match=r"must be \(T, L, 2\) or \(T, L, 3\).*got \(4, 26\)"):
        load_keypoints(p)
    with pytest.raises(MotionPriorError, match="layout names the keypoint order of a .npy array"):
        load_keypoints(tmp_path / "x.json", layout="coco")
