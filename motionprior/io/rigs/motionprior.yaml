# motionprior's own BVH export (motionprior.io.bvh_export.write_bvh): every body point is a
# joint of the same name. The bones leaving the pelvis for the hips and the neck for the
# shoulders hang from zero-offset helper joints (l_hip_bone, ..., r_shoulder_bone), whose names
# identify the rig. Files written in other units name them l_hip_bone_m etc. and need
# rig=motionprior.io.bvh_export.export_rig(units).
#
# Y up, centimetres, the performer faces +Z in the rest pose (their left is +X).
name: motionprior
units: cm
up: y
detect: [l_hip_bone, r_hip_bone, l_shoulder_bone, r_shoulder_bone]
joints:
  pelvis: pelvis
  chest: chest
  neck: neck
  head: head
  l_shoulder: l_shoulder
  l_elbow: l_elbow
  l_wrist: l_wrist
  l_hand: l_hand
  r_shoulder: r_shoulder
  r_elbow: r_elbow
  r_wrist: r_wrist
  r_hand: r_hand
  l_hip: l_hip
  l_knee: l_knee
  l_ankle: l_ankle
  l_toe: l_toe
  r_hip: r_hip
  r_knee: r_knee
  r_ankle: r_ankle
  r_toe: r_toe
