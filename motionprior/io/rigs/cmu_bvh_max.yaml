# The original CMU 31-joint BVH rig in the naming of cgspeed's "3dsMax-friendly" release
# (e.g. cmuconvert-max-136-140, as distributed with bvh11): Hips, LHipJoint, LeftHip, LeftKnee,
# LeftAnkle, LeftToe, lowerback, Chest, Chest2, lowerneck, Neck, Head, LeftCollar,
# LeftShoulder, LeftElbow, LeftWrist, lhand, LFingers, LThumb. The same skeleton as
# cmu_bvh.yaml; only the names differ (and the arms rest along -Y instead of +-X).
#
# Y up, the performer faces +Z in the rest pose (their left is +X).
# Units: one CMU unit is 1/0.45 inch: scale = 0.0254 / 0.45 = 0.056444 m per unit.
name: cmu_bvh_max
scale: 0.056444444444444446
up: y
joints:
  pelvis: Hips
  chest: Chest2            # = cmu_bvh's Spine1
  neck: Neck               # lowerneck has zero offset from Chest2; Neck is the base of the neck
  head: Head
  l_shoulder: LeftShoulder # LeftCollar is the clavicle, at the base of the neck
  l_elbow: LeftElbow
  l_wrist: LeftWrist
  l_hand: LFingers         # base of the fingers; lhand has zero offset from LeftWrist
  r_shoulder: RightShoulder
  r_elbow: RightElbow
  r_wrist: RightWrist
  r_hand: RFingers
  l_hip: LeftHip
  l_knee: LeftKnee
  l_ankle: LeftAnkle
  l_toe: LeftToe           # ball of the foot; LeftToe/End is the toe tip
  r_hip: RightHip
  r_knee: RightKnee
  r_ankle: RightAnkle
  r_toe: RightToe
