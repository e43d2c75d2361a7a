"""load_motion over every real file, rig maps from YAML, overrides and reference frames."""

import numpy as np
import pytest

from motionprior import JOINT_NAMES, MotionPriorError, RIGID_BONES, RigError, load_motion
from motionprior.io import builtin_rigs, load_rig
from motionprior.io.load import reference_pose_frames


TINY_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 90 0 0 0 0 0 0 0
1 90 0 0 0 0 0 0 0
2 90 0 0 0 0 0 0 0
"""


def _rig_yaml(tmp_path, joints: dict, name="toy", extra="units: cm"):
    body = "\n".join(f"  {k}: {v}" for k, v in joints.items())
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"name: {name}\n{extra}\njoints:\n{body}\n")
    return path


def _toy_joint_map():
    # every body point on one of the three points of the tiny file, just to exercise the mapping
    names = ["Hips", "Chest", "Chest/End"]
    return {p: names[i % 3] for i, p in enumerate(JOINT_NAMES)}


def test_user_rig_yaml_without_code_change(tmp_path):
    (tmp_path / "take.bvh").write_text(TINY_BVH)
    rig = _rig_yaml(tmp_path, _toy_joint_map())
    m = load_motion(tmp_path / "take.bvh", rig=rig, fps="native")
    assert m.joints.shape == (3, 20, 3) and m.fps == pytest.approx(30.0, abs=1e-3)
    # units: cm -> metres; Hips at y = 90 cm, Chest 10 cm above
    np.testing.assert_allclose(m.joints[0, 0], [0.0, 0.9, 0.0], atol=1e-6)
    np.testing.assert_allclose(m.joints[:, 1, 1], 1.0, atol=1e-6)
    np.testing.assert_allclose(m.joints[:, 0, 0], [0.0, 0.01, 0.02], atol=1e-6)


def test_rig_errors_name_the_problem(tmp_path):
    (tmp_path / "take.bvh").write_text(TINY_BVH)
    joints = _toy_joint_map()
    joints["l_wrist"] = "NoSuchJoint"
    with pytest.raises(RigError, match=r"take.bvh.*NoSuchJoint"):
        load_motion(tmp_path / "take.bvh", rig=_rig_yaml(tmp_path, joints))
    bad = dict(_toy_joint_map())
    bad["l_tail"] = "Hips"
    with pytest.raises(RigError, match=r"unknown body point.*l_tail"):
        load_rig(_rig_yaml(tmp_path, bad, name="bad"))
    partial = dict(_toy_joint_map())
    del partial["r_toe"]
    with pytest.raises(RigError, match=r"missing \['r_toe'\]"):
        load_rig(_rig_yaml(tmp_path, partial, name="partial"))
    with pytest.raises(RigError, match="units"):
        load_rig(_rig_yaml(tmp_path, _toy_joint_map(), name="u", extra="units: furlong"))
    with pytest.raises(RigError, match="neither a built-in rig"):
        load_motion(tmp_path / "take.bvh", rig="no_such_rig")
    with pytest.raises(RigError, match="no built-in rig matches"):
        load_motion(tmp_path / "take.bvh")


def test_reference_pose_detection():
    rng = np.random.default_rng(0)
    walk = np.cumsum(rng.normal(scale=0.003, size=(100, 20, 3)), axis=0)
    assert reference_pose_frames(walk) == 0
    with_tpose = walk.copy()
    with_tpose[0] += 0.5
    assert reference_pose_frames(with_tpose) == 1
    blended = walk.copy()
    for k, w in enumerate([1.0, 0.6, 0.35, 0.15]):
        blended[k] += 0.5 * w
    assert reference_pose_frames(blended) == 4  # frames 0-3 are all off the take


def test_builtin_rigs_are_valid():
    rigs = builtin_rigs()
    assert {"cmu_bvh", "cc_base", "daz", "cmu_asf"} <= set(rigs)
    for r in rigs.values():
        assert set(r.joints) == set(JOINT_NAMES)


@pytest.fixture(scope="module")
def cmu_motions(shared_data):
    root = shared_data / "mocap" / "cmu"
    return load_motion(root, on_error="raise", progress=False)


def test_every_cmu_file_loads(cmu_motions, shared_data):
    root = shared_data / "mocap" / "cmu"
    files = [p for p in root.rglob("*") if p.suffix.lower() in (".bvh", ".amc")]
    assert len(cmu_motions) == len(files) > 100
    rigs = {m.meta["rig"] for m in cmu_motions}
    assert {"cmu_bvh", "cc_base", "daz", "cmu_asf"} <= rigs
    for m in cmu_motions:
        assert m.fps == 30.0
        assert np.isfinite(m.joints).all()


def test_cmu_rigid_bone_lengths_are_constant(cmu_motions):
    c, p = np.array(RIGID_BONES).T
    worst = 0.0
    for m in cmu_motions:
        if m.num_frames < 2:
            continue
        lengths = np.linalg.norm(m.joints[:, c] - m.joints[:, p], axis=-1)
        worst = max(worst, float(lengths.std(0).max()))
    assert worst < 1e-3, f"worst rigid-bone length std {worst * 1000:.3f} mm"


def test_overrides_and_reference_frames_on_real_data(shared_data):
    root = shared_data / "mocap" / "cmu"
    salsa = load_motion(root / "daz/salsa/01.bvh", fps="native")
    assert salsa.fps == 60.0  # header says 120
    assert salsa.meta["dropped_frames"] >= 3  # T-pose plus the blend into the take
    forced = load_motion(root / "daz/salsa/01.bvh", fps="native", source_fps=120.0)
    assert forced.fps == 120.0
    ref = load_motion(root / "iclone/subjects/007/007_03.bvh", fps="native")
    plain = load_motion(root / "iclone/subjects/007/007_01.bvh", fps="native")
    assert ref.meta["dropped_frames"] >= 1 and plain.meta["dropped_frames"] == 0
    kept = load_motion(root / "iclone/subjects/007/007_03.bvh", fps="native", drop_reference=False)
    assert kept.num_frames == ref.num_frames + ref.meta["dropped_frames"]
    # after dropping, no frame-to-frame jump is left at the start
    step = np.linalg.norm(np.diff(ref.joints[:5], axis=0), axis=-1).max()
    assert step < 0.1


def test_bvh_and_amc_of_the_same_take_agree_after_loading(shared_data):
    root = shared_data / "mocap" / "cmu" / "original" / "fairmotion"
    bvh = load_motion(root / "01_01.bvh")
    amc = load_motion(root / "01_01.amc")
    n = min(bvh.num_frames, amc.num_frames)
    # the BVH lacks CMU's thorax and palm bones: its upper body sits lower. The legs and pelvis
    # are the same bones in both skeletons and agree exactly
    legs = [JOINT_NAMES.index(j) for j in JOINT_NAMES if j.endswith(("hip", "knee", "ankle", "toe"))] + [0]
    d = np.linalg.norm(bvh.joints[:n, legs] - amc.joints[:n, legs], axis=-1)
    assert d.mean() < 0.01, f"mean leg/pelvis distance {d.mean() * 1000:.1f} mm"
    assert bvh.meta["dropped_frames"] == 1 and amc.meta["dropped_frames"] == 0


def test_missing_path_and_bad_suffix(tmp_path):
    with pytest.raises(MotionPriorError, match="no such file"):
        load_motion(tmp_path / "nope.bvh")
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(MotionPriorError, match="unsupported file type"):
        load_motion(tmp_path / "x.txt")
