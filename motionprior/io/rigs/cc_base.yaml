# Reallusion Character Creator / iClone "CC_Base" rig (100 joints with twist, share, finger and
# face bones), as in the iClone re-export of the CMU database. Some files add an RL_BoneRoot
# joint above CC_Base_Hip that turns a Z-up hip into Y up; world positions are Y up either way.
#
# Y up, centimetres, the performer faces +Z in the rest pose (their left is +X).
name: cc_base
units: cm
up: y
joints:
  pelvis: CC_Base_Hip
  chest: CC_Base_Spine02
  neck: CC_Base_NeckTwist01   # base of the neck
  head: CC_Base_Head
  l_shoulder: CC_Base_L_Upperarm
  l_elbow: CC_Base_L_Forearm
  l_wrist: CC_Base_L_Hand
  l_hand: CC_Base_L_Mid1      # knuckle of the middle finger, about 11.5 cm from the wrist
  r_shoulder: CC_Base_R_Upperarm
  r_elbow: CC_Base_R_Forearm
  r_wrist: CC_Base_R_Hand
  r_hand: CC_Base_R_Mid1
  l_hip: CC_Base_L_Thigh
  l_knee: CC_Base_L_Calf
  l_ankle: CC_Base_L_Foot
  l_toe: CC_Base_L_ToeBase    # ball of the foot
  r_hip: CC_Base_R_Thigh
  r_knee: CC_Base_R_Calf
  r_ankle: CC_Base_R_Foot
  r_toe: CC_Base_R_ToeBase
