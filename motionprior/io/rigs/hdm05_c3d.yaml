# HDM05 C3D markers (Vicon Plug-in-Gait-like set of 41 markers, labels "Actor:LFHD" etc.;
# read_c3d drops the "Actor:" prefix), read by motionprior.io.c3d.read_c3d.
#
# Markers sit on the skin, so every body point is an approximation of the joint centre:
# lateral markers (elbow, knee, ankle) lie ~4-6 cm lateral of it, shoulder markers (acromion)
# ~5 cm above it. A list is averaged; a marker listed twice counts twice (a weighted mean).
# Measured against the HDM05 AMC of the same take (HDM_dg_06-03_03_120), the per-point mean
# distance is 3-12 cm (tests/io/test_c3d.py).
#
# Axes: the files are Z up (mm); apply_rig maps (x, y, z) to (x, z, -y). HDM05's AMC files use
# another horizontal heading: the AMC's world is this one turned 90 degrees about the vertical.
name: hdm05_c3d
units: mm
up: z
joints:
  pelvis: [LFWT, RFWT, LBWT, RBWT]        # front and back waist (ASIS / PSIS)
  chest: [T10, STRN]                      # 10th thoracic vertebra and sternum: mid trunk
  neck: [C7, CLAV]                        # 7th cervical vertebra and clavicle notch
  head: [LFHD, RFHD, LBHD, RBHD, C7]      # head-band centroid pulled down toward the skull base
  l_shoulder: LSHO
  l_elbow: LELB
  l_wrist: [LWRA, LWRB]                   # radial and ulnar wrist-bar markers
  l_hand: LFIN                            # 2nd/3rd metacarpal head: knuckles
  r_shoulder: RSHO
  r_elbow: RELB
  r_wrist: [RWRA, RWRB]
  r_hand: RFIN
  # The hip joint centre lies below and medial of the waist markers: weight the same-side
  # waist markers 2, the other side's 1, and the thigh marker 2.
  l_hip: [LFWT, LBWT, LFWT, LBWT, RFWT, RBWT, LTHI, LTHI]
  l_knee: LKNE                            # lateral knee (no medial marker in this set)
  l_ankle: LANK                           # lateral malleolus
  l_toe: [LTOE, LMT5]                     # 2nd and 5th metatarsal heads: ball of the foot
  r_hip: [RFWT, RBWT, RFWT, RBWT, LFWT, LBWT, RTHI, RTHI]
  r_knee: RKNE
  r_ankle: RANK
  r_toe: [RTOE, RMT5]
