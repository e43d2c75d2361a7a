# CMU ASF/AMC skeletons (Acclaim format, as written by VICON BodyLanguage), read by
# motionprior.io.asf_amc.read_asf_amc. Also fits HDM05 ASF/AMC (same 31 bone names, same
# ":units length 0.45", Y up).
#
# Joint names: "root" is the root position; a bone name "b" is where bone b STARTS (the end of
# its parent bone); "b/End" is where it ends.
#
# Units: ":units length 0.45" means 0.45 file units per inch, so one unit is 1/0.45 inch and
#   scale = 0.0254 / 0.45 = 0.0564444... m per unit.
name: cmu_asf
scale: 0.056444444444444446
up: y
joints:
  pelvis: root
  chest: thorax           # top of upperback: mid spine
  neck: lowerneck         # top of thorax: base of the neck
  head: head              # top of upperneck: base of the skull
  l_shoulder: lhumerus    # end of lclavicle: shoulder joint
  l_elbow: lradius
  l_wrist: lwrist         # lwrist is the palm bone (wrist to knuckles, ~10 cm)
  l_hand: lhand           # end of lwrist: knuckles
  r_shoulder: rhumerus
  r_elbow: rradius
  r_wrist: rwrist
  r_hand: rhand
  l_hip: lfemur           # end of lhipjoint: hip joint centre
  l_knee: ltibia
  l_ankle: lfoot
  l_toe: ltoes            # end of lfoot: ball of the foot (toe base)
  r_hip: rfemur
  r_knee: rtibia
  r_ankle: rfoot
  r_toe: rtoes
