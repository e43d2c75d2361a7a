"""The 20 body points of the Howe-Leventon-Freeman body model.

Every array of joints in motionprior, shaped ``(..., J, 3)`` or ``(..., J, 2)`` with ``J = 20``,
follows :data:`JOINT_NAMES` in this exact order.

Example:
    >>> from motionprior.skeleton import JOINT_NAMES, PARENTS, LR_SWAP
    >>> JOINT_NAMES[LR_SWAP[JOINT_NAMES.index("l_wrist")]]
    'r_wrist'
"""

from __future__ import annotations

JOINT_NAMES: tuple[str, ...] = (
    "pelvis", "chest", "neck", "head",
    "l_shoulder", "l_elbow", "l_wrist", "l_hand",
    "r_shoulder", "r_elbow", "r_wrist", "r_hand",
    "l_hip", "l_knee", "l_ankle", "l_toe",
    "r_hip", "r_knee", "r_ankle", "r_toe",
)
NUM_JOINTS = len(JOINT_NAMES)
JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}

_PARENT_NAMES = {
    "pelvis": None, "chest": "pelvis", "neck": "chest", "head": "neck",
    "l_shoulder": "neck", "l_elbow": "l_shoulder", "l_wrist": "l_elbow", "l_hand": "l_wrist",
    "r_shoulder": "neck", "r_elbow": "r_shoulder", "r_wrist": "r_elbow", "r_hand": "r_wrist",
    "l_hip": "pelvis", "l_knee": "l_hip", "l_ankle": "l_knee", "l_toe": "l_ankle",
    "r_hip": "pelvis", "r_knee": "r_hip", "r_ankle": "r_knee", "r_toe": "r_ankle",
}
#: Parent index of every joint (``-1`` for the pelvis), for drawing and bone lengths.
PARENTS: tuple[int, ...] = tuple(
    -1 if _PARENT_NAMES[n] is None else JOINT_INDEX[_PARENT_NAMES[n]] for n in JOINT_NAMES
)
#: ``(child, parent)`` pairs: the 19 segments of the stick figure.
BONES: tuple[tuple[int, int], ...] = tuple((c, p) for c, p in enumerate(PARENTS) if p >= 0)

#: Segments spanned by a single rigid bone in every supported rig. Their lengths are constant
#: over time; the torso links (pelvis-chest-neck, neck-shoulder) cross spine or clavicle joints
#: and may stretch a little.
RIGID_BONES: tuple[tuple[int, int], ...] = tuple(
    (JOINT_INDEX[c], JOINT_INDEX[p])
    for side in ("l", "r")
    for c, p in (
        (f"{side}_elbow", f"{side}_shoulder"), (f"{side}_wrist", f"{side}_elbow"),
        (f"{side}_hand", f"{side}_wrist"), (f"{side}_knee", f"{side}_hip"),
        (f"{side}_ankle", f"{side}_knee"), (f"{side}_toe", f"{side}_ankle"),
    )
)


def _swap_name(name: str) -> str:
    if name.startswith("l_"):
        return "r_" + name[2:]
    if name.startswith("r_"):
        return "l_" + name[2:]
    return name


#: Permutation that exchanges left and right: ``joints[..., LR_SWAP, :]`` relabels a pose.
LR_SWAP: tuple[int, ...] = tuple(JOINT_INDEX[_swap_name(n)] for n in JOINT_NAMES)
