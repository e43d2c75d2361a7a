# The "DAZ-friendly" BVH rig of the CMU database (43 joints: hip, abdomen, chest, neck, head,
# l/rCollar, Shldr, ForeArm, Hand, fingers, l/rButtock, Thigh, Shin, Foot; no toe joint).
# Frame rates are not set here: the salsa files' headers say 120 fps but they are 60 fps, which
# the loader corrects per file.
#
# Y up, centimetres, the performer faces +Z in the rest pose (their left is +X).
name: daz
units: cm
up: y
joints:
  pelvis: hip
  chest: chest
  neck: neck
  head: head
  l_shoulder: lShldr
  l_elbow: lForeArm
  l_wrist: lHand
  l_hand: lMid1          # knuckle of the middle finger, about 9 cm from the wrist
  r_shoulder: rShldr
  r_elbow: rForeArm
  r_wrist: rHand
  r_hand: rMid1
  l_hip: lThigh          # lButtock is a short link from the hip joint down to the thigh
  l_knee: lShin
  l_ankle: lFoot
  l_toe: lFoot/End       # no toe joint: the foot's End Site, about 13 cm ahead of the ankle
  r_hip: rThigh
  r_knee: rShin
  r_ankle: rFoot
  r_toe: rFoot/End
