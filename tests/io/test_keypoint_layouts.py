"""Detector keypoint layouts (COCO family, OpenPose with hands) onto the 20 body points."""

import numpy as np
import pytest

from motionprior import JOINT_NAMES, MotionPriorError
from motionprior.io.keypoint_layouts import (COCO_WHOLEBODY_KEYPOINTS, HALPE136_KEYPOINTS, HALPE26_KEYPOINTS,
                                             HAND_KEYPOINTS, LAYOUTS, coco_to_body, keypoints_to_body,
                                             openpose_to_body)

J = {n: i for i, n in enumerate(JOINT_NAMES)}


def layout_from_body(pts: np.ndarray, names, conf: float = 0.9) -> np.ndarray:
    """Keypoints ``(T, L, 3)`` in the order ``names`` whose body points are ``pts (T, 20, 2)``:
    each hand's knuckles and each foot's toes 2 px either side of the body point; the keypoints
    no body point uses are put far away, so a mapping that read them would show."""
    side = {"left": "l", "right": "r"}
    kp = np.zeros((len(pts), len(names), 3))
    kp[..., 2] = conf
    for i, n in enumerate(names):
        s, _, part = n.partition("_")
        if n.endswith("_ear"):
            kp[:, i, :2] = pts[:, J["head"]] + (5.0 if s == "left" else -5.0)
        elif s in side and part in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
            kp[:, i, :2] = pts[:, J[f"{side[s]}_{part}"]]
        elif part in ("hand_index_mcp", "hand_pinky_mcp"):
            kp[:, i, :2] = pts[:, J[f"{side[s]}_hand"]] + (2.0 if "index" in part else -2.0)
        elif part in ("big_toe", "small_toe"):
            kp[:, i, :2] = pts[:, J[f"{side[s]}_toe"]] + (2.0 if "big" in part else -2.0)
        else:
            kp[:, i, :2] = 5000.0
    return kp


def _body(T=3, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(50, 300, (1, 20, 2)) + rng.normal(0, 3, (T, 20, 2))


@pytest.mark.parametrize("names, hands, toes", [
    (HALPE26_KEYPOINTS, False, True), (COCO_WHOLEBODY_KEYPOINTS, True, True), (HALPE136_KEYPOINTS, True, True),
])
def test_coco_family_layouts_are_told_apart_by_their_count(names, hands, toes):
    pts = _body()
    body, conf = coco_to_body(layout_from_body(pts, names))
    for name in JOINT_NAMES:
        given = not (("hand" in name and not hands) or ("toe" in name and not toes))
        if name in ("pelvis", "chest", "neck"):
            continue  # means of other points, checked below
        if given:
            np.testing.assert_allclose(body[:, J[name]], pts[:, J[name]], atol=1e-4, err_msg=name)
            assert np.allclose(conf[:, J[name]], 0.9)
        else:
            assert np.isnan(body[:, J[name]]).all() and (conf[:, J[name]] == 0).all()
    # the layouts' own neck and mid-hip (far away here) are not used: ours sit elsewhere
    np.testing.assert_allclose(body[:, J["neck"]], 0.5 * (pts[:, J["l_shoulder"]] + pts[:, J["r_shoulder"]]), atol=1e-4)


def test_layout_orders_match_their_definitions():
    assert len(HALPE26_KEYPOINTS) == 26 and HALPE26_KEYPOINTS[17:20] == ("head_top", "neck", "mid_hip")
    assert len(COCO_WHOLEBODY_KEYPOINTS) == 133 and COCO_WHOLEBODY_KEYPOINTS[17] == "left_big_toe"
    assert COCO_WHOLEBODY_KEYPOINTS[91] == "left_hand_wrist" and COCO_WHOLEBODY_KEYPOINTS[112] == "right_hand_wrist"
    assert len(HALPE136_KEYPOINTS) == 136 and HALPE136_KEYPOINTS[94] == "left_hand_wrist"
    assert len(HAND_KEYPOINTS) == 21 and HAND_KEYPOINTS[5] == "index_mcp" and HAND_KEYPOINTS[17] == "pinky_mcp"
    assert all(len(set(names)) == len(names) for names in LAYOUTS.values())


def test_openpose_hands_give_the_hand_points_and_a_missing_knuckle_removes_them():
    pts = _body(T=2)
    kp = layout_from_body(pts, LAYOUTS["body25_hands"])
    body, _ = openpose_to_body(kp)
    np.testing.assert_allclose(body[:, J["r_hand"]], pts[:, J["r_hand"]], atol=1e-4)
    kp[1, LAYOUTS["body25_hands"].index("right_hand_pinky_mcp"), 2] = 0.0   # not detected
    body, conf = openpose_to_body(kp)
    assert np.isnan(body[1, J["r_hand"]]).all() and conf[1, J["r_hand"]] == 0
    assert np.isfinite(body[1, J["l_hand"]]).all()
    without, _ = openpose_to_body(kp[:, :25])
    assert np.isnan(without[:, J["l_hand"]]).all()


def test_keypoints_to_body_checks_the_layout_and_shape():
    assert keypoints_to_body(np.zeros((1, 26, 2)), "halpe26")[0].shape == (1, 20, 2)
    with pytest.raises(MotionPriorError, match="unknown keypoint layout 'mpii'"):
        keypoints_to_body(np.zeros((1, 16, 3)), "mpii")
    with pytest.raises(MotionPriorError, match=r"L in \[133\]; got \(1, 17, 3\)"):
        keypoints_to_body(np.zeros((1, 17, 3)), "coco_wholebody")


def test_human36m_joints_give_the_head_from_nose_and_head_top():
    from motionprior.io.keypoint_layouts import H36M_KEYPOINTS

    pts = _body(T=2, seed=4)
    kp = layout_from_body(pts, H36M_KEYPOINTS)            # root, spine and thorax far away: unused
    kp[:, H36M_KEYPOINTS.index("nose"), :2] = pts[:, J["head"]] + [4.0, 10.0]
    kp[:, H36M_KEYPOINTS.index("head_top"), :2] = pts[:, J["head"]] - [4.0, 10.0]
    points, conf = keypoints_to_body(kp, "h36m")
    np.testing.assert_allclose(points[:, J["head"]], pts[:, J["head"]], atol=1e-3)
    np.testing.assert_allclose(points[:, J["pelvis"]], pts[:, [J["l_hip"], J["r_hip"]]].mean(1), atol=1e-3)
    np.testing.assert_allclose(points[:, J["r_wrist"]], pts[:, J["r_wrist"]], atol=1e-3)
    assert np.isnan(points[:, [J["l_hand"], J["r_hand"], J["l_toe"], J["r_toe"]]]).all()
    assert np.allclose(conf[:, J["head"]], 0.9) and (conf[:, J["l_toe"]] == 0).all()
