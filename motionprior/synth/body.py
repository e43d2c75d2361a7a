"""A kinematic body over the 20 body points: proportions, joint angles and forward kinematics.

Conventions: metres, Y up, floor at ``y = 0``. In the body's own frame +z is forward, +y up and
+x the person's LEFT (right-handed: ``left x up = forward``); a body with yaw ``0`` faces +Z.
Every rigid segment is a fixed offset in its parent's frame, so bone lengths are constant by
construction, and with all angles zero the body stands straight with the feet flat on the floor.

Angle conventions (radians, per frame). ``s = +1`` for the left limb, ``-1`` for the right:

* root ``(yaw, pitch, roll)``: ``R = rot_y(yaw) @ rot_x(pitch) @ rot_z(roll)``; positive yaw
  turns to the left, positive pitch leans forward, positive roll raises the left hip.
* spine (lower: pelvis-chest, upper: chest-neck) and neck (neck-head): ``(flex, lat, twist)``,
  forward bend, bend to the left, turn to the left.
* shoulder and hip: ``(flex, abd, rot)``, limb forward, limb away from the midline, internal
  rotation; elbow and knee: flexion ``>= 0``; wrist ``(flex, deviation)``; ankle
  ``(dorsi, inversion, rot)``, dorsiflexion lifts the toes.

3-DOF joints are swing-twist rotations (:mod:`.rotations`).

Example:
    >>> import numpy as np
    >>> body = random_body(np.random.default_rng(0))
    >>> pose = Pose.zeros(4)
    >>> pose.root_pos[:, 1] = body.pelvis_height
    >>> joints = forward_kinematics(body, pose)  # (T, J, 3) float64 metres
    >>> joints.shape, bool(abs(joints[0, 3, 1] + body.head_top - body.height) < 1e-9)
    ((4, 20, 3), True)
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..skeleton import JOINT_INDEX, NUM_JOINTS
from .rotations import rot_x, rot_y, rot_z, swing, swing_twist

#: Range of the standing height (floor to the top of the head) of generated bodies, metres.
HEIGHT_RANGE = (1.5, 1.95)
_SIDES = (1.0, -1.0)  # left, right


@dataclass(frozen=True)
class Body:
    """Segment lengths of one synthetic person, metres.

    ``height`` is exactly ``ankle_height + shin + thigh + hip_drop + spine_lower + spine_upper +
    neck_to_head + head_top``. The heel is a virtual point (not one of the 20 body points) used
    for heel strike; the toe point lies on the floor when the foot is flat.
    """

    subject: str
    height: float
    ankle_height: float  # ankle joint above the floor, foot flat
    foot_length: float  # ankle to toe, measured along the floor
    heel_back: float  # ankle to heel, measured along the floor
    shin: float
    thigh: float
    hip_drop: float  # hip joints below the pelvis point
    hip_half_width: float
    spine_lower: float  # pelvis to chest
    spine_upper: float  # chest to neck
    neck_to_head: float
    head_top: float  # head point to the top of the skull
    shoulder_half_width: float
    shoulder_drop: float  # shoulder joints below the neck point
    upper_arm: float
    forearm: float
    hand: float  # wrist to the middle of the hand

    @property
    def pelvis_height(self) -> float:
        """Pelvis height standing straight with the feet flat."""
        return self.ankle_height + self.shin + self.thigh + self.hip_drop

    @property
    def leg_reach(self) -> float:
        """Longest hip-to-ankle distance the leg IK uses (knee never fully locked)."""
        return 0.9995 * (self.thigh + self.shin)

    @property
    def toe_offset(self) -> np.ndarray:
        """``(3,)`` toe relative to the ankle in the foot frame."""
        return np.array([0.0, -self.ankle_height, self.foot_length])

    @property
    def heel_offset(self) -> np.ndarray:
        """``(3,)`` virtual heel relative to the ankle in the foot frame."""
        return np.array([0.0, -self.ankle_height, -self.heel_back])

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def random_body(rng: np.random.Generator, *, subject: str | None = None) -> Body:
    """Sample plausible adult proportions (Winter's segment fractions of height, varied).

    Heights come from a normal around 1.72 m clipped to :data:`HEIGHT_RANGE`; leg, torso, arm,
    shoulder and hip proportions vary independently by a few percent (shoulder and hip widths
    by up to about 15 %).

    Example:
        >>> b = random_body(np.random.default_rng(1), subject="s1")
        >>> 1.5 <= b.height <= 1.95 and b.subject
        's1'
    """
    u = rng.uniform
    h = float(np.clip(rng.normal(1.72, 0.1), *HEIGHT_RANGE))
    ankle = h * u(0.038, 0.046)
    legs = h * 0.49 * u(0.95, 1.05)
    thigh_share = u(0.48, 0.52)
    hip_drop = h * u(0.015, 0.025)
    # the torso and head take what is left of the height, split by typical fractions
    rest = h - ankle - legs - hip_drop
    parts = np.array([0.15, 0.15, 0.08, 0.068]) * rng.uniform(0.93, 1.07, 4)
    spine_lower, spine_upper, neck_head, head_top = rest * parts / parts.sum()
    arm = u(0.95, 1.05)
    if subject is None:
        subject = f"synth-{int(rng.integers(16**8)):08x}"
    return Body(
        subject=subject, height=h, ankle_height=ankle,
        foot_length=h * u(0.10, 0.12), heel_back=h * u(0.025, 0.035),
        shin=legs * (1 - thigh_share), thigh=legs * thigh_share,
        hip_drop=hip_drop, hip_half_width=h * 0.052 * u(0.85, 1.15),
        spine_lower=float(spine_lower), spine_upper=float(spine_upper),
        neck_to_head=float(neck_head), head_top=float(head_top),
        shoulder_half_width=h * 0.105 * u(0.9, 1.1), shoulder_drop=h * u(0.025, 0.04),
        upper_arm=h * 0.186 * arm * u(0.97, 1.03), forearm=h * 0.146 * arm * u(0.97, 1.03),
        hand=h * 0.06 * u(0.9, 1.1),
    )


@dataclass
class Pose:
    """Joint angles of a motion, radians, ``T`` frames; limb arrays are ``(T, 2, ...)``, left first.

    Attributes:
        root_pos: ``(T, 3)`` pelvis position, metres.
        root: ``(T, 3)`` yaw, pitch, roll.
        spine: ``(T, 2, 3)`` lower and upper spine ``(flex, lat, twist)``.
        neck: ``(T, 3)`` ``(flex, lat, twist)`` of the head segment.
        shoulder: ``(T, 2, 3)`` ``(flex, abd, rot)``.
        elbow: ``(T, 2)`` flexion.
        wrist: ``(T, 2, 2)`` ``(flex, deviation)``.
        hip: ``(T, 2, 3)`` ``(flex, abd, rot)``.
        knee: ``(T, 2)`` flexion.
        ankle: ``(T, 2, 3)`` ``(dorsi, inversion, rot)``.
    """

    root_pos: np.ndarray
    root: np.ndarray
    spine: np.ndarray
    neck: np.ndarray
    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    hip: np.ndarray
    knee: np.ndarray
    ankle: np.ndarray

    @classmethod
    def zeros(cls, num_frames: int) -> "Pose":
        T = int(num_frames)
        return cls(
            root_pos=np.zeros((T, 3)), root=np.zeros((T, 3)), spine=np.zeros((T, 2, 3)),
            neck=np.zeros((T, 3)), shoulder=np.zeros((T, 2, 3)), elbow=np.zeros((T, 2)),
            wrist=np.zeros((T, 2, 2)), hip=np.zeros((T, 2, 3)), knee=np.zeros((T, 2)),
            ankle=np.zeros((T, 2, 3)),
        )


def root_rotation(root: np.ndarray) -> np.ndarray:
    """``(T, 3, 3)`` pelvis orientation from ``(T, 3)`` yaw, pitch, roll."""
    return rot_y(root[:, 0]) @ rot_x(root[:, 1]) @ rot_z(root[:, 2])


def spine_rotation(angles: np.ndarray) -> np.ndarray:
    """``(..., 3, 3)`` local rotation of a spine or neck joint from ``(..., 3)`` flex, lat, twist."""
    return swing_twist(angles[..., 0], -angles[..., 1], angles[..., 2])


def limb_rotation(angles: np.ndarray, side: float) -> np.ndarray:
    """``(..., 3, 3)`` local rotation of a shoulder or hip from ``(..., 3)`` flex, abd, rot."""
    return swing_twist(-angles[..., 0], side * angles[..., 1], -side * angles[..., 2])


def limb_swing(flex: np.ndarray, abd: np.ndarray, side: float) -> np.ndarray:
    """The swing part of :func:`limb_rotation` (no axial rotation)."""
    return swing(-np.asarray(flex), side * np.asarray(abd))


def ankle_rotation(angles: np.ndarray, side: float) -> np.ndarray:
    """``(..., 3, 3)`` local rotation of an ankle from ``(..., 3)`` dorsi, inversion, rot."""
    return swing_twist(-angles[..., 0], -side * angles[..., 1], -side * angles[..., 2])


def _apply(R: np.ndarray, v) -> np.ndarray:
    return np.einsum("...ij,j->...i", R, np.asarray(v, np.float64))


def forward_kinematics(body: Body, pose: Pose) -> np.ndarray:
    """Positions of the 20 body points, ``(T, J, 3)`` float64 metres, from joint angles.

    Example:
        >>> body = random_body(np.random.default_rng(0))
        >>> pose = Pose.zeros(1)
        >>> pose.elbow[:, 0] = np.pi / 2  # left forearm points forward
        >>> j = forward_kinematics(body, pose)
        >>> bool(j[0, 6, 2] - j[0, 5, 2] > 0.9 * body.forearm)
        True
    """
    T = pose.root.shape[0]
    out = np.zeros((T, NUM_JOINTS, 3))
    ji = JOINT_INDEX
    R0 = root_rotation(pose.root)
    pelvis = pose.root_pos
    out[:, ji["pelvis"]] = pelvis
    R_lower = R0 @ spine_rotation(pose.spine[:, 0])
    chest = pelvis + _apply(R_lower, (0.0, body.spine_lower, 0.0))
    R_upper = R_lower @ spine_rotation(pose.spine[:, 1])
    neck = chest + _apply(R_upper, (0.0, body.spine_upper, 0.0))
    R_head = R_upper @ spine_rotation(pose.neck)
    out[:, ji["chest"]], out[:, ji["neck"]] = chest, neck
    out[:, ji["head"]] = neck + _apply(R_head, (0.0, body.neck_to_head, 0.0))
    for k, (side, p) in enumerate(zip(_SIDES, "lr")):
        shoulder = neck + _apply(R_upper, (side * body.shoulder_half_width, -body.shoulder_drop, 0))
        R_arm = R_upper @ limb_rotation(pose.shoulder[:, k], side)
        elbow = shoulder + _apply(R_arm, (0.0, -body.upper_arm, 0.0))
        R_fore = R_arm @ rot_x(-pose.elbow[:, k])
        wrist = elbow + _apply(R_fore, (0.0, -body.forearm, 0.0))
        R_hand = R_fore @ rot_x(-pose.wrist[:, k, 0]) @ rot_z(side * pose.wrist[:, k, 1])
        out[:, ji[f"{p}_shoulder"]], out[:, ji[f"{p}_elbow"]] = shoulder, elbow
        out[:, ji[f"{p}_wrist"]] = wrist
        out[:, ji[f"{p}_hand"]] = wrist + _apply(R_hand, (0.0, -body.hand, 0.0))

        hip = pelvis + _apply(R0, (side * body.hip_half_width, -body.hip_drop, 0.0))
        R_thigh = R0 @ limb_rotation(pose.hip[:, k], side)
        knee = hip + _apply(R_thigh, (0.0, -body.thigh, 0.0))
        R_shin = R_thigh @ rot_x(pose.knee[:, k])
        ankle = knee + _apply(R_shin, (0.0, -body.shin, 0.0))
        R_foot = R_shin @ ankle_rotation(pose.ankle[:, k], side)
        out[:, ji[f"{p}_hip"]], out[:, ji[f"{p}_knee"]] = hip, knee
        out[:, ji[f"{p}_ankle"]] = ankle
        out[:, ji[f"{p}_toe"]] = ankle + _apply(R_foot, body.toe_offset)
    return out
