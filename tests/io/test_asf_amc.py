"""CMU ASF/AMC reader: hand-checkable forward kinematics, malformed files, real CMU/HDM05 data,
and agreement with the BVH of the same take."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motionprior.errors import MotionFormatError, MotionPriorError
from motionprior.io.asf_amc import (
    euler_matrix, find_asf, read_amc, read_asf, read_asf_amc,
)
from motionprior.io.rig import apply_rig, detect_rig, load_rig
from motionprior.skeleton import JOINT_INDEX, JOINT_NAMES, LR_SWAP, RIGID_BONES

# A two-bone chain along +x: "upper" (length 2, axis 0) then "lower" (length 1) whose local
# frame is turned 90 degrees about z, so its rx turns about the world y axis.
ASF = """\
# test skeleton
:version 1.10
:name test
:units
  mass 1.0
  length 1.0
  angle deg
:documentation
  two bones
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name upper
     direction 1 0 0
     length 2
     axis 0 0 0  XYZ
    dof rx ry rz
    limits (-180.0 180.0)
           (-180.0 180.0)
           (-180.0 180.0)
  end
  begin
     id 2
     name lower
     direction 1 0 0
     length 1
     axis 0 0 90  XYZ
    dof rx
    limits (-180.0 180.0)
  end
:hierarchy
  begin
    root upper
    upper lower
  end
"""

AMC = """\
#!OML:ASF test.asf
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 0 0 0
upper 0 0 0
lower 0
2
root 0 0 0 0 0 90
upper 0 0 0
lower 0
3
root 0 0 0 0 0 0
upper 0 0 90
lower 90
"""


def _write(tmp_path: Path, asf: str = ASF, amc: str = AMC, stem: str = "07_01") -> Path:
    subject = stem.split("_")[0]
    (tmp_path / f"{subject}.asf").write_text(asf)
    amc_path = tmp_path / f"{stem}.amc"
    amc_path.write_text(amc)
    return amc_path


def _pos(tracks, name: str) -> np.ndarray:
    return tracks.positions[:, tracks.names.index(name)]


# ------------------------------------------------------------------------------------------
# forward kinematics on hand-checkable skeletons


def test_names_fps_and_shapes(tmp_path):
    tracks = read_asf_amc(_write(tmp_path))
    assert tracks.names == ["root", "upper", "upper/End", "lower", "lower/End"]
    assert tracks.positions.shape == (3, 5, 3)
    assert tracks.positions.dtype == np.float64
    assert tracks.fps == 120.0
    assert read_asf_amc(_write(tmp_path), fps=60).fps == 60.0
    assert tracks.meta["asf_path"].endswith("07.asf")
    np.testing.assert_array_equal(tracks.meta["frame_numbers"], [1, 2, 3])


def test_rest_pose_translated(tmp_path):
    tracks = read_asf_amc(_write(tmp_path))
    np.testing.assert_allclose(tracks.positions[0], [[1, 2, 3], [1, 2, 3], [3, 2, 3], [3, 2, 3],
                                                     [4, 2, 3]], atol=1e-12)


def test_root_rotation_turns_whole_chain(tmp_path):
    tracks = read_asf_amc(_write(tmp_path))
    # rz = 90 deg maps +x to +y.
    np.testing.assert_allclose(_pos(tracks, "upper/End")[1], [0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(_pos(tracks, "lower/End")[1], [0, 3, 0], atol=1e-12)


def test_bone_with_axis_rotates_about_its_local_frame(tmp_path):
    tracks = read_asf_amc(_write(tmp_path))
    # upper: rz 90 -> points along +y, ends at (0, 2, 0).
    np.testing.assert_allclose(_pos(tracks, "upper/End")[2], [0, 2, 0], atol=1e-12)
    # lower: C = Rz(90) maps the local x axis to world y, so C Rx(90) C^-1 = Ry(90), which takes
    # +x to -z; the parent's Rz(90) leaves -z alone: the end is (0, 2, 0) + (0, 0, -1).
    np.testing.assert_allclose(_pos(tracks, "lower")[2], [0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(_pos(tracks, "lower/End")[2], [0, 2, -1], atol=1e-12)


def test_dof_order_is_rotation_order(tmp_path):
    # "dof rz rx": rz is applied first. With rz = 90 then rx = 90: +x -> +y -> +z.
    asf = ASF.replace("dof rx ry rz", "dof rz rx").replace(
        "    limits (-180.0 180.0)\n           (-180.0 180.0)\n           (-180.0 180.0)\n",
        "    limits (-180.0 180.0)\n           (-180.0 180.0)\n")
    amc = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nupper 90 90\nlower 0\n"
    tracks = read_asf_amc(_write(tmp_path, asf, amc))
    np.testing.assert_allclose(_pos(tracks, "upper/End")[0], [0, 0, 2], atol=1e-12)


def test_radians_and_root_orientation(tmp_path):
    # ASF in radians, AMC without :DEGREES (so radians too); the root frame is turned 90 deg
    # about z, which turns the root's rx into a rotation about world y.
    asf = ASF.replace("angle deg", "angle rad").replace("axis 0 0 90  XYZ", "axis 0 0 0  XYZ")
    asf = asf.replace("orientation 0 0 0", f"orientation 0 0 {np.pi / 2}")
    amc = f":FULLY-SPECIFIED\n1\nroot 0 0 0 {np.pi / 2} 0 0\nupper 0 0 0\nlower 0\n"
    tracks = read_asf_amc(_write(tmp_path, asf, amc))
    np.testing.assert_allclose(_pos(tracks, "lower/End")[0], [0, 0, -3], atol=1e-9)


def test_euler_matrix_order():
    a, b = 0.3, -0.7
    rx = euler_matrix(np.array([a]), "x")
    ry = euler_matrix(np.array([b]), "y")
    np.testing.assert_allclose(euler_matrix(np.array([a, b, 0.0]), "xyz"), ry @ rx, atol=1e-12)
    batch = euler_matrix(np.random.default_rng(0).normal(size=(5, 3)), "zyx")
    np.testing.assert_allclose(batch @ np.swapaxes(batch, -1, -2), np.broadcast_to(np.eye(3), (5, 3, 3)),
                               atol=1e-12)


def test_length_dof_stretches_bone(tmp_path):
    asf = ASF.replace("    dof rx\n    limits (-180.0 180.0)\n", "    dof rx l\n    limits (-180.0 180.0)\n"
                      "           (-1 1)\n")
    amc = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nupper 0 0 0\nlower 0 0.5\n"
    tracks = read_asf_amc(_write(tmp_path, asf, amc))
    np.testing.assert_allclose(_pos(tracks, "lower/End")[0], [3.5, 0, 0], atol=1e-12)


def test_partially_specified_file_keeps_rest_values(tmp_path):
    amc = ":DEGREES\n1\nroot 0 0 0 0 0 0\nupper 0 0 90\n"
    tracks = read_asf_amc(_write(tmp_path, amc=amc))
    np.testing.assert_allclose(_pos(tracks, "lower/End")[0], [0, 3, 0], atol=1e-12)


def test_read_asf_skeleton(tmp_path):
    skel = read_asf(_write(tmp_path).with_name("07.asf"))
    assert list(skel.bones) == ["upper", "lower"]
    assert skel.children == {"root": ("upper",), "upper": ("lower",)}
    assert skel.bones["upper"].dof == ("rx", "ry", "rz")
    assert skel.bones["upper"].limits.shape == (3, 2)
    np.testing.assert_allclose(skel.bones["lower"].axis, [0, 0, np.pi / 2])
    assert skel.length_unit == 1.0 and skel.angle_unit == "deg"


# ------------------------------------------------------------------------------------------
# finding the skeleton


@pytest.mark.parametrize("amc_name, asf_name", [
    ("01_01.amc", "01.asf"),
    ("HDM_dg_06-03_03_120.amc", "HDM_dg.asf"),
    ("walk.amc", "only.asf"),
])
def test_find_asf(tmp_path, amc_name, asf_name):
    (tmp_path / asf_name).write_text(ASF)
    (tmp_path / amc_name).write_text(AMC)
    assert find_asf(tmp_path / amc_name) == tmp_path / asf_name


def test_find_asf_prefers_subject_over_other_asf(tmp_path):
    for name in ("01.asf", "02.asf"):
        (tmp_path / name).write_text(ASF)
    (tmp_path / "02_05.amc").write_text(AMC)
    assert find_asf(tmp_path / "02_05.amc").name == "02.asf"


def test_missing_asf_names_what_was_searched(tmp_path):
    (tmp_path / "05_01.amc").write_text(AMC)
    with pytest.raises(MotionPriorError, match=r"05_01\.asf.*05\.asf") as err:
        read_asf_amc(tmp_path / "05_01.amc")
    assert "found no .asf" in str(err.value)


def test_ambiguous_asf_is_an_error(tmp_path):
    for name in ("a.asf", "b.asf"):
        (tmp_path / name).write_text(ASF)
    (tmp_path / "05_01.amc").write_text(AMC)
    with pytest.raises(MotionPriorError, match=r"'a\.asf', 'b\.asf'"):
        read_asf_amc(tmp_path / "05_01.amc")


def test_explicit_asf_path(tmp_path):
    (tmp_path / "skel.asf").write_text(ASF)
    (tmp_path / "take.amc").write_text(AMC)
    (tmp_path / "other.asf").write_text(ASF)
    tracks = read_asf_amc(tmp_path / "take.amc", tmp_path / "skel.asf")
    assert tracks.meta["asf_path"].endswith("skel.asf")
    with pytest.raises(MotionPriorError, match="nope.asf"):
        read_asf_amc(tmp_path / "take.amc", tmp_path / "nope.asf")


# ------------------------------------------------------------------------------------------
# malformed AMC: message names the file, the line and the frame


def _amc_error(tmp_path, amc: str) -> MotionFormatError:
    path = _write(tmp_path, amc=amc)
    with pytest.raises(MotionFormatError) as err:
        read_asf_amc(path)
    assert "07_01.amc" in str(err.value)
    return err.value


def test_truncated_last_frame(tmp_path):
    err = _amc_error(tmp_path, AMC.rsplit("lower 90", 1)[0])
    assert err.frame == 3 and err.line == 12
    assert "frame 3" in str(err) and "line 12" in str(err)
    assert "lower" in str(err) and "truncated" in str(err)


def test_truncated_mid_line(tmp_path):
    err = _amc_error(tmp_path, AMC.rsplit("upper 0 0 90", 1)[0] + "upper 0 0")
    assert (err.line, err.frame) == (14, 3)
    assert "expected 3 number(s), got 2" in str(err) and "upper" in str(err)


def test_wrong_root_value_count(tmp_path):
    err = _amc_error(tmp_path, AMC.replace("root 1 2 3 0 0 0", "root 1 2 3 0 0 0 7"))
    assert (err.line, err.frame) == (5, 1)
    assert "expected 6 number(s), got 7" in str(err) and "TX TY TZ RX RY RZ" in str(err)


def test_non_numeric_value(tmp_path):
    err = _amc_error(tmp_path, AMC.replace("upper 0 0 90", "upper 0 abc 90"))
    assert (err.line, err.frame) == (14, 3)
    assert "'abc'" in str(err) and "value 2" in str(err)


def test_non_finite_value(tmp_path):
    err = _amc_error(tmp_path, AMC.replace("upper 0 0 90", "upper 0 nan 90"))
    assert (err.line, err.frame) == (14, 3) and "finite" in str(err)


def test_unknown_bone(tmp_path):
    err = _amc_error(tmp_path, AMC.replace("lower 0\n2", "lowr 0\n2"))
    assert (err.line, err.frame) == (7, 1)
    assert "unknown bone 'lowr'" in str(err) and "07.asf" in str(err)


def test_bone_given_twice(tmp_path):
    err = _amc_error(tmp_path, AMC.replace("lower 0\n2", "lower 0\nlower 0\n2"))
    assert (err.line, err.frame) == (8, 1) and "twice" in str(err)


def test_frame_numbers_must_count_up(tmp_path):
    err = _amc_error(tmp_path, AMC.replace("\n3\n", "\n5\n"))
    assert (err.line, err.frame) == (12, 5) and "follows frame 2" in str(err)


def test_bone_line_before_first_frame(tmp_path):
    err = _amc_error(tmp_path, ":FULLY-SPECIFIED\n:DEGREES\nroot 0 0 0 0 0 0\n")
    assert err.line == 3 and "before the first frame" in str(err)


def test_no_frames(tmp_path):
    err = _amc_error(tmp_path, ":FULLY-SPECIFIED\n:DEGREES\n")
    assert "no frames" in str(err)


# ------------------------------------------------------------------------------------------
# malformed ASF


def _asf_error(tmp_path, asf: str) -> MotionFormatError:
    path = _write(tmp_path, asf=asf)
    with pytest.raises(MotionFormatError) as err:
        read_asf_amc(path)
    assert "07.asf" in str(err.value)
    return err.value


def test_asf_missing_bonedata(tmp_path):
    err = _asf_error(tmp_path, ASF.split(":bonedata")[0] + ":hierarchy\n  begin\n  end\n")
    assert "missing section ':bonedata'" in str(err)


def test_asf_missing_root(tmp_path):
    err = _asf_error(tmp_path, ASF.split(":root")[0] + ":bonedata" + ASF.split(":bonedata")[1])
    assert "missing section ':root'" in str(err)


def test_asf_missing_hierarchy(tmp_path):
    err = _asf_error(tmp_path, ASF.split(":hierarchy")[0])
    assert "missing section ':hierarchy'" in str(err)


def test_asf_non_numeric_direction(tmp_path):
    err = _asf_error(tmp_path, ASF.replace("direction 1 0 0\n     length 2", "direction 1 x 0\n     length 2"))
    assert err.line == 19 and "'x'" in str(err) and "direction" in str(err)


def test_asf_truncated_bone_block(tmp_path):
    err = _asf_error(tmp_path, ASF.split("  end\n  begin\n     id 2")[0])
    assert err.line == 16 and "no 'end'" in str(err)


def test_asf_unknown_bone_in_hierarchy(tmp_path):
    err = _asf_error(tmp_path, ASF.replace("upper lower\n", "upper lower hand\n"))
    assert err.line == 39 and "'hand'" in str(err)


def test_asf_bone_not_in_hierarchy(tmp_path):
    err = _asf_error(tmp_path, ASF.replace("    upper lower\n", ""))
    assert "['lower']" in str(err) and "not in :hierarchy" in str(err)


def test_asf_limits_count(tmp_path):
    err = _asf_error(tmp_path, ASF.replace("    dof rx\n", "    dof rx rz\n"))
    assert err.line == 34 and "2 dof but 1 limits" in str(err)


def test_asf_unsupported_dof(tmp_path):
    err = _asf_error(tmp_path, ASF.replace("    dof rx\n", "    dof tx\n"))
    assert err.line == 33 and "tx" in str(err)


def test_asf_missing_length(tmp_path):
    err = _asf_error(tmp_path, ASF.replace("     length 1\n", ""))
    assert "'lower' has no 'length'" in str(err)


def test_asf_bad_units(tmp_path):
    err = _asf_error(tmp_path, ASF.replace("angle deg", "angle grad"))
    assert err.line == 7 and "deg or rad" in str(err)


def test_read_amc_missing_file(tmp_path):
    skel = read_asf(_write(tmp_path).with_name("07.asf"))
    with pytest.raises(MotionPriorError, match="cannot read"):
        read_amc(tmp_path / "nope.amc", skel)


# ------------------------------------------------------------------------------------------
# real data (MOTIONPRIOR_DATA)

REAL = {
    "cmu_01_01": "mocap/cmu/original/fairmotion/01_01.amc",
    "cmu_11_01": "mocap/cmu/original/fairmotion/11_01.amc",
    "hdm05": "mocap/hdm05/HDM_dg_06-03_03_120.amc",
}
EXPECTED_FRAMES = {"cmu_01_01": 2751, "cmu_11_01": 597, "hdm05": 202}


def _real_joints(root: Path, key: str) -> np.ndarray:
    tracks = read_asf_amc(root / REAL[key])
    return apply_rig(tracks, load_rig("cmu_asf")).astype(np.float64)


@pytest.mark.parametrize("key", sorted(REAL))
def test_real_amc_loads_and_maps(shared_data, key):
    tracks = read_asf_amc(shared_data / REAL[key])
    assert tracks.positions.shape == (EXPECTED_FRAMES[key], 61, 3)
    assert tracks.fps == 120.0 and tracks.meta["length_unit"] == 0.45
    assert np.isfinite(tracks.positions).all()
    assert detect_rig(tracks.names, tracks.path).name == "cmu_asf"
    joints = apply_rig(tracks, load_rig("cmu_asf"))
    assert joints.shape == (EXPECTED_FRAMES[key], 20, 3)


@pytest.mark.parametrize("key", sorted(REAL))
def test_real_rigid_bones_constant(shared_data, key):
    joints = _real_joints(shared_data, key)
    lengths = np.stack([np.linalg.norm(joints[:, c] - joints[:, p], axis=-1) for c, p in RIGID_BONES], 1)
    assert lengths.std(axis=0).max() < 1e-3  # metres
    assert (lengths.mean(axis=0) > 0.05).all() and (lengths.mean(axis=0) < 0.6).all()


@pytest.mark.parametrize("key", sorted(REAL))
def test_real_body_is_plausible(shared_data, key):
    joints = _real_joints(shared_data, key)
    j = JOINT_INDEX
    # Skull base above the balls of the feet: about 0.87 of stature, so 1.3-1.75 m for adults.
    height = np.median(joints[:, j["head"], 1] - joints[:, [j["l_toe"], j["r_toe"]], 1].min(axis=1))
    assert 1.3 < height < 1.75, height
    assert np.median(joints[:, j["pelvis"], 1]) > np.median(joints[:, j["l_knee"], 1])
    assert np.median(joints[:, j["neck"], 1]) > np.median(joints[:, j["chest"], 1])
    # The left side is on the performer's left: with Y up, left = up x forward.
    left = joints[:, j["l_shoulder"]] - joints[:, j["r_shoulder"]]
    forward = joints[:, [j["l_toe"], j["r_toe"]]].mean(1) - joints[:, [j["l_ankle"], j["r_ankle"]]].mean(1)
    facing = np.einsum("ti,ti->t", left, np.cross([0.0, 1.0, 0.0], forward))
    assert np.mean(facing > 0) > 0.95


# ------------------------------------------------------------------------------------------
# cross-format: 01_01.bvh and 01_01.amc are the same take

# Both files share the legs, pelvis and spine up to Spine1/thorax. The BVH (cgspeed-style
# conversion, shipped by fairmotion) drops two CMU bones: "thorax" (Neck and LeftShoulder sit
# on Spine1 with zero offset) and the palm bone "lwrist" (LeftFingerBase has zero offset), so
# its head and arms sit one rotated thorax vector (2.06488 units = 11.7 cm) lower.
SAME_POINTS = ["pelvis", "chest", "l_hip", "l_knee", "l_ankle", "l_toe",
               "r_hip", "r_knee", "r_ankle", "r_toe"]
SHIFTED_POINTS = ["head", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist"]


def _bvh_and_amc(root: Path):
    bvh = pytest.importorskip("motionprior.io.bvh", reason="motionprior.io.bvh is not written yet")
    folder = root / "mocap/cmu/original/fairmotion"
    amc_tracks = read_asf_amc(folder / "01_01.amc")
    bvh_joints = apply_rig(bvh.read_bvh(folder / "01_01.bvh"), load_rig("cmu_bvh")).astype(np.float64)
    amc_joints = apply_rig(amc_tracks, load_rig("cmu_asf")).astype(np.float64)
    return amc_tracks, amc_joints, bvh_joints


def _best_offset(a: np.ndarray, b: np.ndarray, search: range) -> tuple[int, np.ndarray]:
    """The offset ``k`` minimising the mean distance of ``a[t]`` to ``b[t + k]``, and the
    aligned per-frame per-joint distances ``(T', 20)`` in metres."""
    best = None
    for k in search:
        t = np.arange(max(0, -k), min(len(a), len(b) - k))
        dist = np.linalg.norm(a[t] - b[t + k], axis=-1)
        if best is None or dist.mean() < best[1].mean():
            best = (k, dist)
    return best


def test_bvh_and_amc_of_the_same_take_agree(shared_data):
    amc_tracks, amc, bvh = _bvh_and_amc(shared_data)
    offset, dist = _best_offset(amc, bvh, range(-10, 11))
    # BVH frame 0 is an added T-pose; BVH frame t + 1 is AMC frame t.
    assert offset == 1 and len(bvh) == len(amc) + 1
    per_joint = dist.mean(axis=0) * 1000
    print("\nBVH vs AMC, mean distance per body point (mm) at offset", offset)
    for name, mm in zip(JOINT_NAMES, per_joint):
        print(f"  {name:11s} {mm:7.1f}")
    for name in SAME_POINTS:  # same definition in both files: the same numbers
        assert per_joint[JOINT_INDEX[name]] < 2.0, name

    # The rest differs by exactly the bones the BVH dropped, which shows that every joint
    # rotation agrees too.
    a = {n: amc_tracks.positions[:, k] * load_rig("cmu_asf").scale for k, n in enumerate(amc_tracks.names)}
    t = np.arange(len(amc))
    thorax = a["lowerneck"] - a["thorax"]  # (T, 3), the thorax bone
    for name in SHIFTED_POINTS:
        err = np.linalg.norm(amc[:, JOINT_INDEX[name]] - thorax - bvh[t + offset, JOINT_INDEX[name]], axis=-1)
        assert err.max() < 2e-3, name
        assert abs(per_joint[JOINT_INDEX[name]] - 116.55) < 1.0, name  # 2.06488 units
    # BVH Neck1 = Spine1 + the lowerneck bone; BVH LFingers = wrist + the lhand bone.
    neck = a["thorax"] + (a["lowerneck/End"] - a["lowerneck"])
    assert np.linalg.norm(neck - bvh[t + offset, JOINT_INDEX["neck"]], axis=-1).max() < 2e-3
    for side in "lr":
        hand = a[f"{side}wrist"] - thorax + (a[f"{side}hand/End"] - a[f"{side}hand"])
        err = np.linalg.norm(hand - bvh[t + offset, JOINT_INDEX[f"{side}_hand"]], axis=-1)
        assert err.max() < 2e-3, side


def test_bvh_and_amc_left_right_agree(shared_data):
    _, amc, bvh = _bvh_and_amc(shared_data)
    offset, dist = _best_offset(amc, bvh, range(1, 2))
    _, swapped = _best_offset(amc[:, list(LR_SWAP)], bvh, range(1, 2))
    lr = [JOINT_INDEX[n] for n in JOINT_NAMES if n[:2] in ("l_", "r_")]
    # Mislabelled sides would put each limb point a shoulder or hip width away.
    assert dist[:, lr].mean() < 0.5 * swapped[:, lr].mean()
    for name in ("l_knee", "l_ankle", "l_toe", "r_knee", "r_ankle", "r_toe"):
        assert dist[:, JOINT_INDEX[name]].mean() < swapped[:, JOINT_INDEX[name]].mean() - 0.05
