"""Tests of motionprior.io.bvh: hand-computed forward kinematics on tiny synthetic files,
every malformed-file error, and (with MOTIONPRIOR_DATA set) all the real CMU BVH files."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from motionprior.errors import MotionFormatError
from motionprior.io.bvh import fps_from_frame_time, read_bvh
from motionprior.io.rig import apply_rig, builtin_rigs, detect_rig
from motionprior.skeleton import JOINT_INDEX, RIGID_BONES

# ----------------------------------------------------------------------------------------------
# Synthetic files

CHAIN = """\
HIERARCHY
ROOT root
{{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT mid
  {{
    OFFSET 0 1 0
    CHANNELS 3 {mid_order}
    JOINT tip
    {{
      OFFSET 1 0 0
      CHANNELS 3 Yrotation Xrotation Zrotation
      End Site
      {{
        OFFSET 0 0 2
      }}
    }}
  }}
}}
MOTION
Frames: {num_frames}
Frame Time: 0.0333333
{frames}"""


def chain_text(mid_order: str, frames: list[list[float]]) -> str:
    return CHAIN.format(
        mid_order=mid_order, num_frames=len(frames),
        frames="".join(" ".join(f"{v:g}" for v in row) + "\n" for row in frames),
    )


def write(tmp_path: Path, text: str, name: str = "take.bvh") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def line_of(text: str, needle: str, occurrence: int = 1) -> int:
    """1-based number of the line holding the ``occurrence``-th match of ``needle``."""
    count = 0
    for number, line in enumerate(text.splitlines(), start=1):
        if needle in line:
            count += 1
            if count == occurrence:
                return number
    raise AssertionError(f"{needle!r} not in text")


# Rotations by +90 degrees, right-handed: Rx: y->z, z->-y; Ry: z->x, x->-z; Rz: x->y, y->-x.
# Channel columns: root Xp Yp Zp Zr Xr Yr | mid (3 rotations) | tip Yr Xr Zr.
ZERO = [0.0] * 12


def test_chain_rest_pose_is_the_sum_of_offsets(tmp_path):
    tracks = read_bvh(write(tmp_path, chain_text("Zrotation Xrotation Yrotation", [ZERO])))
    assert tracks.names == ["root", "mid", "tip", "tip/End"]
    np.testing.assert_allclose(
        tracks.positions[0], [[1, 2, 3], [1, 3, 3], [2, 3, 3], [2, 3, 5]], atol=1e-12)
    assert tracks.positions.dtype == np.float64
    assert tracks.fps == 30.0
    assert tracks.meta["parents"].tolist() == [-1, 0, 1, 2]
    assert tracks.meta["is_end_site"].tolist() == [False, False, False, True]


def test_chain_fk_by_hand(tmp_path):
    # root: moved by (10, 0, 0), Rz 90. mid (ZXY): Rx 90. tip (YXZ): Ry 90.
    frame = [10, 0, 0, 90, 0, 0, 0, 90, 0, 90, 0, 0]
    tracks = read_bvh(write(tmp_path, chain_text("Zrotation Xrotation Yrotation", [ZERO, frame])))
    # root = (1,2,3)+(10,0,0). mid = root + Rz(0,1,0) = root + (-1,0,0).
    # tip = mid + Rz Rx (1,0,0) = mid + (0,1,0).
    # End = tip + Rz Rx Ry (0,0,2) = tip + Rz Rx (2,0,0) = tip + (0,2,0).
    np.testing.assert_allclose(
        tracks.positions[1], [[11, 2, 3], [10, 2, 3], [10, 3, 3], [10, 5, 3]], atol=1e-12)
    assert tracks.positions.shape == (2, 4, 3)


@pytest.mark.parametrize(
    "order, row, tip_step",
    [
        # mid Z=90 then X=90: R = Rz Rx; Rx (1,0,0) = (1,0,0), then Rz: (0,1,0).
        ("Zrotation Xrotation Yrotation", [90, 90, 0], [0, 1, 0]),
        # mid X=90 then Z=90: R = Rx Rz; Rz (1,0,0) = (0,1,0), then Rx: (0,0,1).
        ("Xrotation Zrotation Yrotation", [90, 90, 0], [0, 0, 1]),
        # X=90 then Z=-90 (columns follow CHANNELS): Rz(-90) (1,0,0) = (0,-1,0), Rx: (0,0,-1).
        ("Xrotation Zrotation Yrotation", [90, -90, 0], [0, 0, -1]),
        # YXZ with Y=90, X=90: R = Ry Rx; Rx (1,0,0) = (1,0,0), then Ry: (0,0,-1).
        ("Yrotation Xrotation Zrotation", [90, 90, 0], [0, 0, -1]),
        # ZYX with Z=90, Y=90: R = Rz Ry; Ry (1,0,0) = (0,0,-1), then Rz keeps it.
        ("Zrotation Yrotation Xrotation", [90, 90, 0], [0, 0, -1]),
    ],
)
def test_channel_order_is_intrinsic(tmp_path, order, row, tip_step):
    frame = [0] * 6 + row + [0, 0, 0]
    tracks = read_bvh(write(tmp_path, chain_text(order, [frame])))
    pos = tracks.positions[0]
    np.testing.assert_allclose(pos[2] - pos[1], tip_step, atol=1e-12)


def test_6_channel_non_root_and_0_channel_joints(tmp_path):
    text = """HIERARCHY
ROOT root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT slider
  {
    OFFSET 0 0 1
    CHANNELS 6 Zrotation Xposition Yposition Zposition Xrotation Yrotation
    JOINT fixed
    {
      OFFSET 2 0 0
      CHANNELS 0
      End Site
      {
        OFFSET 0 3 0
      }
    }
  }
  JOINT bare
  {
    OFFSET 0 -1 0
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.01
5 0 0 90 0 0  0 1 0 0 0 0
"""
    tracks = read_bvh(write(tmp_path, text))
    assert tracks.names == ["root", "slider", "fixed", "fixed/End", "bare", "bare/End"]
    assert tracks.fps == 100.0
    pos = tracks.positions[0]
    # root at (5,0,0) turned by Rz 90. slider: translation offset+position = (1,0,1), turned by
    # the root: (0,1,1). Its own rotation is zero here. fixed = slider + (2,0,0).
    np.testing.assert_allclose(pos[0], [5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(pos[1], [5, 1, 1], atol=1e-12)
    np.testing.assert_allclose(pos[2], [5, 3, 1], atol=1e-12)  # Rz (2,0,0) = (0,2,0)
    np.testing.assert_allclose(pos[3], [2, 3, 1], atol=1e-12)  # Rz (0,3,0) = (-3,0,0)
    np.testing.assert_allclose(pos[4], [6, 0, 0], atol=1e-12)  # Rz (0,-1,0) = (1,0,0)
    np.testing.assert_allclose(pos[5], [7, 0, 0], atol=1e-12)


def test_slider_rotation_listed_before_its_position(tmp_path):
    # Position channels translate first whatever their place in CHANNELS.
    text = """HIERARCHY
ROOT root
{
  OFFSET 0 0 0
  CHANNELS 3 Zrotation Xrotation Yrotation
  JOINT slider
  {
    OFFSET 0 0 0
    CHANNELS 4 Zrotation Xposition Yposition Zposition
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.01
0 0 0 90 0 2 0
"""
    pos = read_bvh(write(tmp_path, text)).positions[0]
    np.testing.assert_allclose(pos[1], [0, 2, 0], atol=1e-12)
    np.testing.assert_allclose(pos[2], [0, 3, 0], atol=1e-12)  # Rz (1,0,0) = (0,1,0)


def test_crlf_tabs_and_braces_on_the_name_line(tmp_path):
    text = chain_text("Zrotation Xrotation Yrotation", [ZERO, ZERO]).replace("  ", "\t")
    text = text.replace("ROOT root\n{", "ROOT root {").replace("\n", "\r\n")
    tracks = read_bvh(write(tmp_path, text))
    assert tracks.positions.shape == (2, 4, 3)
    np.testing.assert_allclose(tracks.positions[1, 3], [2, 3, 5], atol=1e-12)


def test_zero_frames(tmp_path):
    tracks = read_bvh(write(tmp_path, chain_text("Zrotation Xrotation Yrotation", [])))
    assert tracks.positions.shape == (0, 4, 3)


@pytest.mark.parametrize(
    "text, fps",
    [(".0083333", 120.0), ("0.00833333", 120.0), ("0.016667", 60.0), ("0.0333333", 30.0),
     ("0.04", 25.0), ("8.333333e-3", 120.0), ("0.011", 1 / 0.011)],
)
def test_fps_snaps_only_within_the_printed_precision(text, fps):
    assert fps_from_frame_time(text) == pytest.approx(fps, rel=1e-12)


# ----------------------------------------------------------------------------------------------
# Malformed files


def assert_format_error(path: Path, *, line: int | None = None, frame: int | None = None,
                        match: str = "") -> MotionFormatError:
    with pytest.raises(MotionFormatError) as info:
        read_bvh(path)
    message = str(info.value)
    assert path.name in message and str(path) == info.value.path
    if line is not None:
        assert f"line {line}" in message and info.value.line == line, message
    if frame is not None:
        assert f"frame {frame}" in message and info.value.frame == frame, message
    assert re.search(match, message), message
    return info.value


GOOD = chain_text("Zrotation Xrotation Yrotation", [ZERO, ZERO, ZERO])


def test_truncated_hierarchy(tmp_path):
    text = GOOD[: GOOD.index("End Site")]
    path = write(tmp_path, text, "cut.bvh")
    assert_format_error(path, line=len(text.splitlines()), match=r"truncated.*'tip'")


def test_truncated_inside_an_end_site(tmp_path):
    text = GOOD[: GOOD.index("OFFSET 0 0 2") + len("OFFSET 0 0 2")]
    assert_format_error(write(tmp_path, text), match="truncated inside the End Site of 'tip'")


def test_fewer_frames_than_stated(tmp_path):
    text = GOOD.replace("Frames: 3", "Frames: 5")
    last = len(text.splitlines())
    err = assert_format_error(write(tmp_path, text), line=last, frame=3,
                              match="truncated.*says 5 frames, found 3")
    assert "5" in str(err) and "3" in str(err)


def test_last_frame_line_cut_short(tmp_path):
    text = GOOD.rstrip("\n")[:-6]  # the last line loses 3 of its 12 values, and its newline
    assert_format_error(write(tmp_path, text), line=len(text.splitlines()), frame=2,
                        match="truncated: its last frame line has 9 of 12 values; expected 3 "
                              "frames, found 2")


def test_more_frames_than_stated(tmp_path):
    text = GOOD.replace("Frames: 3", "Frames: 2")
    assert_format_error(write(tmp_path, text), line=len(text.splitlines()), frame=2,
                        match="more frame lines than 'Frames: 2'")


def test_wrong_value_count_on_a_frame_line(tmp_path):
    lines = GOOD.splitlines(keepends=True)
    first = line_of(GOOD, "Frame Time") + 1
    lines[first] = "0 " * 13 + "\n"  # the second frame line gets 13 values
    text = "".join(lines)
    assert_format_error(write(tmp_path, text), line=first + 1, frame=1,
                        match="expected 12 .*got 13")


def test_non_numeric_value(tmp_path):
    lines = GOOD.splitlines(keepends=True)
    first = line_of(GOOD, "Frame Time") + 1
    lines[first + 1] = "0 0 0 0 0 abc 0 0 0 0 0 0\n"
    text = "".join(lines)
    assert_format_error(write(tmp_path, text), line=first + 2, frame=2,
                        match="non-numeric value 'abc'")


def test_non_finite_value(tmp_path):
    text = GOOD.replace("0 0 0 0 0 0 0 0 0 0 0 0\n", "0 0 0 0 0 nan 0 0 0 0 0 0\n", 1)
    assert_format_error(write(tmp_path, text), line=line_of(text, "nan"), frame=0,
                        match="non-finite value 'nan'")


def test_non_numeric_offset(tmp_path):
    text = GOOD.replace("OFFSET 1 0 0", "OFFSET 1 x 0")
    assert_format_error(write(tmp_path, text), line=line_of(text, "OFFSET 1 x 0"),
                        match="non-numeric value 'x' in OFFSET of 'tip'")


def test_missing_motion(tmp_path):
    text = GOOD[: GOOD.index("MOTION")]
    assert_format_error(write(tmp_path, text), match="MOTION section is missing")


def test_motion_keyword_misspelt(tmp_path):
    text = GOOD.replace("MOTION", "MOTON")
    assert_format_error(write(tmp_path, text), line=line_of(text, "MOTON"),
                        match="expected 'ROOT' or 'MOTION'.*'MOTON'")


def test_missing_frames_header(tmp_path):
    text = GOOD.replace("Frames: 3\n", "")
    assert_format_error(write(tmp_path, text), line=line_of(text, "Frame Time"),
                        match="expected 'Frames: N'")


def test_missing_frame_time_header(tmp_path):
    text = GOOD.replace("Frame Time: 0.0333333\n", "")
    assert_format_error(write(tmp_path, text), line=line_of(text, "Frames:") + 1,
                        match="expected 'Frame Time: SECONDS'")


def test_bad_frame_count_and_frame_time(tmp_path):
    text = GOOD.replace("Frames: 3", "Frames: three")
    assert_format_error(write(tmp_path, text, "a.bvh"), line=line_of(text, "Frames:"),
                        match="whole number")
    text = GOOD.replace("Frame Time: 0.0333333", "Frame Time: 0")
    assert_format_error(write(tmp_path, text, "b.bvh"), line=line_of(text, "Frame Time"),
                        match="must be positive")


def test_extra_closing_brace(tmp_path):
    text = GOOD.replace("MOTION", "}\nMOTION")
    assert_format_error(write(tmp_path, text), line=line_of(text, "MOTION") - 1,
                        match="unbalanced braces: '}' without a matching '{'")


def test_missing_closing_brace(tmp_path):
    lines = GOOD.splitlines(keepends=True)
    motion = line_of(GOOD, "MOTION")
    del lines[motion - 2]  # the root's closing brace
    text = "".join(lines)
    assert_format_error(write(tmp_path, text), line=motion - 1,
                        match="unbalanced braces: 'MOTION' reached while joint 'root'")


def test_unknown_channel_name(tmp_path):
    text = GOOD.replace("Yrotation Xrotation Zrotation", "Yrotation Wrotation Zrotation")
    assert_format_error(write(tmp_path, text), line=line_of(text, "Wrotation"),
                        match="unknown channel name 'Wrotation' in joint 'tip'")


def test_channel_count_mismatch(tmp_path):
    text = GOOD.replace("CHANNELS 3 Yrotation", "CHANNELS 4 Yrotation")
    assert_format_error(write(tmp_path, text), line=line_of(text, "CHANNELS 4"),
                        match="says 4 but lists 3")


def test_not_a_bvh_file(tmp_path):
    assert_format_error(write(tmp_path, "hello\n"), line=1, match="starts with 'HIERARCHY'")
    assert_format_error(write(tmp_path, "", "empty.bvh"), match="starts with 'HIERARCHY'")


def test_duplicate_joint_name(tmp_path):
    text = GOOD.replace("JOINT tip", "JOINT mid")
    assert_format_error(write(tmp_path, text), line=line_of(text, "JOINT mid", 2),
                        match="'mid' is used twice")


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_bvh(tmp_path / "nope.bvh")


# ----------------------------------------------------------------------------------------------
# Real data: every BVH file of $MOTIONPRIOR_DATA/mocap/cmu

#: Which built-in rig each data folder must be detected as.
EXPECTED_RIG = {"daz": "daz", "iclone": "cc_base", "original/fairmotion": "cmu_bvh",
                "original/bvh11": "cmu_bvh_max"}


def data_root() -> Path:
    if "MOTIONPRIOR_DATA" not in os.environ:
        pytest.skip("real-data test: set MOTIONPRIOR_DATA to the shared data folder")
    root = Path(os.environ["MOTIONPRIOR_DATA"]) / "mocap" / "cmu"
    if not root.is_dir():
        pytest.skip(f"real-data test: {root} does not exist")
    return root


@pytest.fixture(scope="session")
def real_bvh() -> dict[str, dict]:
    """Every real BVH file, read and mapped once: relative path -> summary with the mapped
    ``(T, 20, 3)`` body points in metres (the full JointTracks would take ~300 MB)."""
    root = data_root()
    files = sorted(root.rglob("*.bvh"))
    assert files, f"no .bvh files under {root}"
    out = {}
    for path in files:
        tracks = read_bvh(path)
        rig = detect_rig(tracks.names, str(path))
        out[path.relative_to(root).as_posix()] = {
            "rig": rig.name, "fps": tracks.fps, "names": tracks.names,
            "joints": apply_rig(tracks, rig), "frames_stated": tracks.positions.shape[0],
        }
    return out


def test_real_files_parse_and_map_with_the_right_rig(real_bvh):
    assert len(real_bvh) >= 100
    for rel, item in real_bvh.items():
        folder = next(f for f in EXPECTED_RIG if rel.startswith(f + "/"))
        assert item["rig"] == EXPECTED_RIG[folder], rel
        joints = item["joints"]
        assert joints.ndim == 3 and joints.shape[1:] == (20, 3) and len(joints) >= 3, rel
        assert np.isfinite(joints).all(), rel


def test_real_frame_counts_and_rates(real_bvh):
    assert len(real_bvh["daz/standard.bvh"]["joints"]) == 3
    for rel, item in real_bvh.items():
        if rel.startswith("iclone/"):
            assert item["fps"] == 60.0, rel
        elif rel != "daz/standard.bvh":
            assert item["fps"] == 120.0, rel  # salsa's true 60 fps is the loader's business


def test_real_end_site_names(real_bvh):
    names = real_bvh["daz/salsa/01.bvh"]["names"]
    assert "lFoot/End" in names and "rFoot/End" in names
    assert len([n for n in names if not n.endswith("/End")]) == 43


def test_real_rigid_bones_keep_their_length(real_bvh):
    child, parent = np.array(RIGID_BONES).T
    worst = {}
    for rel, item in real_bvh.items():
        j = item["joints"].astype(np.float64)
        lengths = np.linalg.norm(j[:, child] - j[:, parent], axis=-1)
        std = lengths.std(axis=0)
        rel_std = std / lengths.mean(axis=0)
        if std.max() > worst.get(item["rig"], (-1.0,))[0]:
            worst[item["rig"]] = (std.max(), rel_std.max(), rel)
        assert std.max() < 1e-3 and rel_std.max() < 0.01, (rel, std.max(), rel_std.max())
    print("\nworst rigid-bone length std per rig: " + "; ".join(
        f"{rig} {s * 1e3:.2g} mm ({r * 100:.2g} %, {f})" for rig, (s, r, f) in worst.items()))


def test_real_body_height_is_plausible(real_bvh):
    # The head point is the base of the skull, at about 87 % of the standing height; the most
    # upright frame (a T-pose or a standing frame in every take here) gives the height.
    feet = [JOINT_INDEX[n] for n in ("l_toe", "r_toe", "l_ankle", "r_ankle")]
    for rel, item in real_bvh.items():
        j = item["joints"]
        head_over_feet = (j[:, JOINT_INDEX["head"], 1] - j[:, feet, 1].min(axis=1)).max()
        height = head_over_feet / 0.87
        assert 1.3 < height < 2.1, (rel, height)


def test_real_left_is_the_performers_left(real_bvh):
    # Knees bend forwards: for thigh d1 and shin d2, d1 x d2 points to the performer's left
    # (Y up). So it must agree with l_hip - r_hip wherever a knee is bent by > 20 degrees.
    for rel, item in real_bvh.items():
        j = item["joints"].astype(np.float64)
        left = j[:, JOINT_INDEX["l_hip"]] - j[:, JOINT_INDEX["r_hip"]]
        votes = []
        for side in "lr":
            thigh = j[:, JOINT_INDEX[f"{side}_knee"]] - j[:, JOINT_INDEX[f"{side}_hip"]]
            shin = j[:, JOINT_INDEX[f"{side}_ankle"]] - j[:, JOINT_INDEX[f"{side}_knee"]]
            normal = np.cross(thigh, shin)
            sin = np.linalg.norm(normal, axis=1) / (
                np.linalg.norm(thigh, axis=1) * np.linalg.norm(shin, axis=1))
            bent = sin > np.sin(np.deg2rad(20))
            votes.append(np.einsum("ti,ti->t", normal[bent], left[bent]) > 0)
        votes = np.concatenate(votes)
        if votes.size >= 10:
            assert votes.mean() > 0.9, (rel, votes.mean())


def test_builtin_bvh_rigs_are_found_by_detection():
    rigs = builtin_rigs()
    for name in ("cmu_bvh", "cmu_bvh_max", "cc_base", "daz"):
        assert name in rigs
        names = sorted(rigs[name].required_names)
        assert detect_rig(names, "<test>").name == name
