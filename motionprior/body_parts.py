"""The 14 rigid body parts drawn by the synthetic renderer and followed by appearance trackers.

Each part spans a segment between two of the 20 body points (:data:`~motionprior.skeleton.JOINT_NAMES`):
its part-local coordinate ``s`` runs from 0 at the start joint to 1 at the end joint.
Arrays over parts, shaped ``(..., P)`` with ``P = 14``, follow :data:`PART_NAMES` in this order.

Example:
    >>> from motionprior.body_parts import PART_NAMES, PART_JOINTS
    >>> len(PART_NAMES), PART_JOINTS["l_forearm"]
    (14, ('l_elbow', 'l_wrist'))
"""

from __future__ import annotations

PART_NAMES: tuple[str, ...] = (
    "head", "torso",
    "l_upper_arm", "l_forearm", "l_hand", "l_thigh", "l_shin", "l_foot",
    "r_upper_arm", "r_forearm", "r_hand", "r_thigh", "r_shin", "r_foot",
)
NUM_PARTS = len(PART_NAMES)
PART_INDEX: dict[str, int] = {name: i for i, name in enumerate(PART_NAMES)}

_LIMBS = {
    "upper_arm": ("shoulder", "elbow"), "forearm": ("elbow", "wrist"), "hand": ("wrist", "hand"),
    "thigh": ("hip", "knee"), "shin": ("knee", "ankle"), "foot": ("ankle", "toe"),
}
#: ``(start joint, end joint)`` of every part: the segment its ``s`` coordinate runs along.
PART_JOINTS: dict[str, tuple[str, str]] = {
    "head": ("neck", "head"),
    "torso": ("pelvis", "neck"),
    **{f"{side}_{limb}": (f"{side}_{a}", f"{side}_{b}")
       for side in ("l", "r") for limb, (a, b) in _LIMBS.items()},
}
assert set(PART_JOINTS) == set(PART_NAMES)
