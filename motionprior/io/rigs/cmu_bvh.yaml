# The original CMU 31-joint BVH rig, in the naming of cgspeed's conversion of the CMU ASF/AMC
# as distributed with fairmotion (Hips, LHipJoint, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase,
# LowerBack, Spine, Spine1, Neck, Neck1, Head, LeftShoulder, LeftArm, ..., LFingers, LThumb).
# For cgspeed's 3ds-Max naming of the same skeleton (LeftHip, Chest2, LeftWrist, ...) see
# cmu_bvh_max.yaml.
#
# Y up, the performer faces +Z in the rest pose (their left is +X).
# Units: one CMU unit is 1/0.45 inch, so scale = 0.0254 / 0.45 = 0.056444 m per unit (the same
# factor as cmu_asf.yaml, so the BVH and the AMC of one take agree).
name: cmu_bvh
scale: 0.056444444444444446
up: y
joints:
  pelvis: Hips
  chest: Spine1            # top of the two spine segments (Neck has zero offset from it)
  neck: Neck1              # Neck sits on Spine1 with zero offset; Neck1 is the base of the neck
  head: Head
  l_shoulder: LeftArm      # LeftShoulder is the clavicle, at the base of the neck
  l_elbow: LeftForeArm
  l_wrist: LeftHand
  # LFingers is the base of the fingers (the README's "LeftHandIndex1" is this joint's name in
  # cgspeed's MotionBuilder release). The conversion drops the CMU palm bone (LeftFingerBase
  # has a zero offset), so this hand is short: 4 cm wrist to LFingers, 7 cm to LFingers/End.
  l_hand: LFingers
  r_shoulder: RightArm
  r_elbow: RightForeArm
  r_wrist: RightHand
  r_hand: RFingers
  l_hip: LeftUpLeg         # LHipJoint has zero offset from Hips
  l_knee: LeftLeg
  l_ankle: LeftFoot
  l_toe: LeftToeBase       # ball of the foot; LeftToeBase/End is the toe tip
  r_hip: RightUpLeg
  r_knee: RightLeg
  r_ankle: RightFoot
  r_toe: RightToeBase
