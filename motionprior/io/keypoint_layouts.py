"""Other detectors' keypoint layouts onto the 20 body points: COCO-17, Halpe-26, COCO-WholeBody,
Halpe-136, OpenPose's BODY_25 / COCO-18 (with or without its hands) and Human3.6M's 17 joints.

Most 2D pose detectors write one of these: HRNet, ViTPose, RTMPose and Detectron2 (COCO-17,
RTMPose also COCO-WholeBody and Halpe-26), AlphaPose (COCO-17, Halpe-26, Halpe-136), OpenPose;
2D fed to lifters trained on Human3.6M (VideoPose3D, MotionBERT) is often in its 17-joint
order (``keypoints_to_body(kp, "h36m")``). Human3.6M's root, spine and thorax are not used.
Pixels are the video's own, ``u`` right, ``v`` down; "left" is the person's left.

=============  ==================================================  =============================
body point     keypoints (weights)                                 layouts that have them
=============  ==================================================  =============================
pelvis         left_hip, right_hip (1/2 each)                      all
chest          both shoulders and both hips (1/4 each)             all
neck           left_shoulder, right_shoulder (1/2 each) (not       all
               OpenPose's or Halpe's neck, which sit higher)
head           left_ear, right_ear (1/2 each); Human3.6M: nose,    all
               head_top (1/2 each)
shoulder ...   the same-named keypoint (shoulder, elbow, wrist,    all
ankle          hip, knee, ankle)
hand           the hand's index and little-finger knuckles         COCO-WholeBody, Halpe-136,
               (``index_mcp``, ``pinky_mcp``; 1/2 each)            OpenPose with ``--hand``
toe            big_toe, small_toe (1/2 each)                       all but COCO-17, COCO-18,
                                                                   Human3.6M
=============  ==================================================  =============================

The points a layout lacks are left to the prior. On eight held-out CMU motions (P-MPJPE over
all 20 points, clean 2D / variant e): all 20 points 41.8 / 51.1 mm (COCO-WholeBody, Halpe-136),
without the hands (BODY_25, Halpe-26) 45.8 / 55.6, without hands and toes (COCO-17) 50.0 / 62.4.

Example:
    >>> import numpy as np
    >>> kp = np.zeros((1, 17, 3)); kp[..., 2] = 0.9
    >>> kp[0, COCO_KEYPOINTS.index("left_hip"), :2] = (110, 200)
    >>> kp[0, COCO_KEYPOINTS.index("right_hip"), :2] = (90, 200)
    >>> points, conf = coco_to_body(kp)
    >>> points[0, 0].tolist(), round(float(conf[0, 0]), 2), bool(np.isnan(points[0, 7]).all())   # pelvis; l_hand
    ([100.0, 200.0], 0.9, True)
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..errors import MotionPriorError
from ..skeleton import JOINT_NAMES
from .keypoints2d import landmarks_to_body, mapping_weights

#: COCO's 17 person keypoints, in their index order.
COCO_KEYPOINTS: tuple[str, ...] = (
    "nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee",
    "right_knee", "left_ankle", "right_ankle",
)
#: The 21 points of one hand (OpenPose, COCO-WholeBody and Halpe order): wrist, then each finger
#: from its base joint to its tip.
HAND_KEYPOINTS: tuple[str, ...] = ("wrist",) + tuple(
    f"{finger}_{joint}" for finger, joints in (("thumb", ("cmc", "mcp", "ip", "tip")),
                                               ("index", ("mcp", "pip", "dip", "tip")),
                                               ("middle", ("mcp", "pip", "dip", "tip")),
                                               ("ring", ("mcp", "pip", "dip", "tip")),
                                               ("pinky", ("mcp", "pip", "dip", "tip")))
    for joint in joints)


def _hands() -> tuple[str, ...]:
    return tuple(f"{side}_hand_{n}" for side in ("left", "right") for n in HAND_KEYPOINTS)


def _face(count: int) -> tuple[str, ...]:
    return tuple(f"face_{i}" for i in range(count))


#: AlphaPose's Halpe-26: COCO-17, head top, neck, mid-hip, then the feet.
HALPE26_KEYPOINTS: tuple[str, ...] = COCO_KEYPOINTS + (
    "head_top", "neck", "mid_hip", "left_big_toe", "right_big_toe", "left_small_toe", "right_small_toe",
    "left_heel", "right_heel",
)
#: COCO-WholeBody's 133: COCO-17, the feet, 68 face points, the left hand, the right hand.
COCO_WHOLEBODY_KEYPOINTS: tuple[str, ...] = COCO_KEYPOINTS + (
    "left_big_toe", "left_small_toe", "left_heel", "right_big_toe", "right_small_toe", "right_heel",
) + _face(68) + _hands()
#: Halpe-136: Halpe-26, 68 face points, the left hand, the right hand.
HALPE136_KEYPOINTS: tuple[str, ...] = HALPE26_KEYPOINTS + _face(68) + _hands()
#: OpenPose's BODY_25 keypoints, in their index order.
OPENPOSE_BODY25: tuple[str, ...] = (
    "nose", "neck", "right_shoulder", "right_elbow", "right_wrist", "left_shoulder", "left_elbow",
    "left_wrist", "mid_hip", "right_hip", "right_knee", "right_ankle", "left_hip", "left_knee",
    "left_ankle", "right_eye", "left_eye", "right_ear", "left_ear", "left_big_toe", "left_small_toe",
    "left_heel", "right_big_toe", "right_small_toe", "right_heel",
)
#: OpenPose's older COCO-18 keypoints (BODY_25 without the mid-hip and feet).
OPENPOSE_COCO18: tuple[str, ...] = tuple(n for n in OPENPOSE_BODY25 if n != "mid_hip" and "toe" not in n
                                         and "heel" not in n)

#: Human3.6M's 17 joints in the order of VideoPose3D's ``h36m`` layout (and of most lifters
#: trained on Human3.6M): the root, the right leg, the left leg, spine, thorax, nose, head top,
#: the left arm, the right arm.
H36M_KEYPOINTS: tuple[str, ...] = (
    "root", "right_hip", "right_knee", "right_ankle", "left_hip", "left_knee", "left_ankle", "spine",
    "thorax", "nose", "head_top", "left_shoulder", "left_elbow", "left_wrist", "right_shoulder",
    "right_elbow", "right_wrist",
)

#: Layout name -> its keypoint names, in index order. ``body25_hands`` and ``coco18_hands`` are
#: OpenPose's pose keypoints followed by ``hand_left_keypoints_2d`` and ``hand_right_keypoints_2d``.
LAYOUTS = MappingProxyType({
    "coco": COCO_KEYPOINTS, "halpe26": HALPE26_KEYPOINTS, "coco_wholebody": COCO_WHOLEBODY_KEYPOINTS,
    "halpe136": HALPE136_KEYPOINTS, "body25": OPENPOSE_BODY25, "coco18": OPENPOSE_COCO18,
    "body25_hands": OPENPOSE_BODY25 + _hands(), "coco18_hands": OPENPOSE_COCO18 + _hands(),
    "h36m": H36M_KEYPOINTS,
})
#: The COCO-family layout of each keypoint count (COCO results lists, AlphaPose, MMPose).
COCO_FAMILY = MappingProxyType({17: "coco", 26: "halpe26", 133: "coco_wholebody", 136: "halpe136"})
#: OpenPose's layout of each keypoint count (pose keypoints, or pose then both hands).
OPENPOSE_FAMILY = MappingProxyType({25: "body25", 18: "coco18", 67: "body25_hands", 60: "coco18_hands"})


def body_mapping(names: tuple[str, ...]) -> dict[str, tuple[tuple[str, float], ...]]:
    """Body point -> ``((keypoint, weight), ...)`` for a layout with keypoint ``names`` (the
    table in the module docstring; ``()`` for a body point the layout cannot give)."""
    have = set(names)
    m = {
        "pelvis": (("left_hip", 0.5), ("right_hip", 0.5)),
        "chest": (("left_shoulder", 0.25), ("right_shoulder", 0.25), ("left_hip", 0.25), ("right_hip", 0.25)),
        "neck": (("left_shoulder", 0.5), ("right_shoulder", 0.5)),
        "head": (("left_ear", 0.5), ("right_ear", 0.5)) if "left_ear" in have else (("nose", 0.5), ("head_top", 0.5)),
    }
    for s, side in (("l", "left"), ("r", "right")):
        for part in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
            m[f"{s}_{part}"] = ((f"{side}_{part}", 1.0),)
        hand = ((f"{side}_hand_index_mcp", 0.5), (f"{side}_hand_pinky_mcp", 0.5))
        toe = ((f"{side}_big_toe", 0.5), (f"{side}_small_toe", 0.5))
        m[f"{s}_hand"] = hand if {k for k, _ in hand} <= have else ()
        m[f"{s}_toe"] = toe if {k for k, _ in toe} <= have else ()
    return {name: m[name] for name in JOINT_NAMES}


_WEIGHTS = {name: mapping_weights(body_mapping(names), names) for name, names in LAYOUTS.items()}


def keypoints_to_body(keypoints, layout: str) -> tuple[np.ndarray, np.ndarray]:
    """A detector's keypoints in one of :data:`LAYOUTS` onto the 20 body points.

    Args:
        keypoints: ``(T, L, 3)`` ``[u_px, v_px, confidence]`` (or ``(T, L, 2)``: confidence 1;
            ``(L, 2 | 3)`` for one frame) in the order of ``LAYOUTS[layout]``; NaN where
            undetected.
        layout: a key of :data:`LAYOUTS`.

    Returns:
        ``points`` ``(T, 20, 2)`` float32 pixels (NaN where the layout has no such point or one
        of its keypoints is missing) and ``confidence`` ``(T, 20)`` float32 in ``[0, 1]``, the
        smallest among the keypoints used.

    Example:
        >>> kp = np.full((2, 133, 3), np.nan)
        >>> points, conf = keypoints_to_body(kp, "coco_wholebody")
        >>> points.shape, float(conf.max())
        ((2, 20, 2), 0.0)
    """
    if layout not in LAYOUTS:
        raise MotionPriorError(f"unknown keypoint layout {layout!r}; expected one of {sorted(LAYOUTS)}")
    kp = keypoint_array(keypoints, (len(LAYOUTS[layout]),), f"keypoints_to_body({layout!r})")
    return landmarks_to_body(kp, _WEIGHTS[layout])


def keypoint_array(keypoints, counts, what: str) -> np.ndarray:
    """``(T, L, 3)`` float64 from ``(T, L, 2 | 3)`` or ``(L, 2 | 3)``, confidence 1 where absent."""
    kp = np.asarray(keypoints, dtype=np.float64)
    if kp.ndim == 2:
        kp = kp[None]
    if kp.ndim != 3 or kp.shape[1] not in counts or kp.shape[2] not in (2, 3):
        raise MotionPriorError(f"{what}: keypoints must have shape (T, L, 2) or (T, L, 3) [u_px, v_px, confidence] "
                               f"with L in {sorted(counts)}; got {tuple(kp.shape)}")
    if kp.shape[2] == 2:
        kp = np.concatenate([kp, np.where(np.isfinite(kp).all(-1, keepdims=True), 1.0, np.nan)], -1)
    return kp


def coco_to_body(keypoints) -> tuple[np.ndarray, np.ndarray]:
    """COCO-family keypoints onto the 20 body points: COCO-17, Halpe-26, COCO-WholeBody (133) or
    Halpe-136, told apart by their count (:data:`COCO_FAMILY`).

    Args:
        keypoints: ``(T, L, 3)`` ``[u_px, v_px, confidence]`` (or ``(T, L, 2)``: confidence 1),
            ``L`` in 17, 26, 133, 136, in that layout's order; NaN where undetected.

    Returns:
        ``points`` ``(T, 20, 2)`` float32 pixels and ``confidence`` ``(T, 20)`` float32 in
        ``[0, 1]``; COCO-17 has no hands or toes, Halpe-26 no hands.
    """
    kp = keypoint_array(keypoints, tuple(COCO_FAMILY), "coco_to_body")
    return landmarks_to_body(kp, _WEIGHTS[COCO_FAMILY[kp.shape[1]]])


def openpose_to_body(keypoints) -> tuple[np.ndarray, np.ndarray]:
    """OpenPose's BODY_25 or COCO-18 keypoints (optionally followed by both hands) onto the 20
    body points.

    Args:
        keypoints: ``(T, L, 3)`` ``[u_px, v_px, confidence]``: ``L = 25`` (:data:`OPENPOSE_BODY25`),
            18 (:data:`OPENPOSE_COCO18`), or those plus 42: the left hand's 21 points, then the
            right hand's (:data:`HAND_KEYPOINTS`). A point with confidence 0 is OpenPose's "not
            detected" and comes out missing.

    Returns:
        ``points`` ``(T, 20, 2)`` float32 pixels and ``confidence`` ``(T, 20)`` float32.

    Example:
        >>> kp = np.zeros((1, 25, 3))
        >>> points, conf = openpose_to_body(kp)            # nothing detected
        >>> bool(np.isnan(points).all()), float(conf.max())
        (True, 0.0)
    """
    kp = keypoint_array(keypoints, tuple(OPENPOSE_FAMILY), "openpose_to_body").copy()
    kp[kp[..., 2] <= 0] = np.nan
    return landmarks_to_body(kp, _WEIGHTS[OPENPOSE_FAMILY[kp.shape[1]]])
