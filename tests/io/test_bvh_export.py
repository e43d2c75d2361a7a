"""Tests of motionprior.io.bvh_export: write_bvh -> load_motion round trips, rigid_joints, the
file's structure (also through the independent bvhio parser) and input errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motionprior import load_motion
from motionprior.errors import MotionPriorError, RigError
from motionprior.io.bvh import read_bvh
from motionprior.io.bvh_export import _compose, _euler, export_rig, rigid_joints, write_bvh
from motionprior.skeleton import BONES, JOINT_NAMES
from motionprior.synth import generate_motion

HELPERS = ("l_hip_bone", "r_hip_bone", "l_shoulder_bone", "r_shoulder_bone")


def motion(kind: str, num_frames: int = 40, fps: float = 30.0):
    return generate_motion(kind, num_frames=num_frames, fps=fps, rng=np.random.default_rng(0))


def bone_lengths(j: np.ndarray) -> np.ndarray:
    c, p = np.array(BONES).T
    return np.linalg.norm(j[:, c] - j[:, p], axis=-1)


@pytest.mark.parametrize("kind", ["walk", "turn", "jump"])
def test_round_trip_through_load_motion(tmp_path: Path, kind: str):
    m = motion(kind)
    path = tmp_path / f"{kind}.bvh"
    encoded = write_bvh(path, m.joints, m.fps)
    assert encoded.shape == m.joints.shape
    back = load_motion(path)
    assert back.meta["rig"] == "motionprior"
    assert back.meta["dropped_frames"] == 0
    assert back.fps == 30.0 and back.num_frames == m.num_frames
    assert np.abs(back.joints - encoded).max() < 1e-3  # 1 mm; measured ~5e-7 m
    # The synthetic body is rigid already, so the file reproduces the input itself.
    assert np.abs(encoded - m.joints).max() < 1e-5


def test_forward_kinematics_is_exact_in_float64(tmp_path: Path):
    m = motion("turn")
    path = tmp_path / "turn.bvh"
    encoded = write_bvh(path, m.joints, m.fps)
    tracks = read_bvh(path)
    idx = [tracks.names.index(n) for n in JOINT_NAMES]
    assert np.abs(tracks.positions[:, idx] * 0.01 - encoded).max() < 1e-7


def test_angles_are_continuous(tmp_path: Path):
    m = motion("turn", num_frames=90)
    path = tmp_path / "turn.bvh"
    write_bvh(path, m.joints, m.fps)
    values = read_bvh(path).meta["channel_values"][:, 3:]  # rotation channels (degrees)
    assert np.abs(np.diff(values, axis=0)).max() < 45.0


def test_native_fps_is_kept(tmp_path: Path):
    m = motion("walk", num_frames=24, fps=60.0)
    path = tmp_path / "walk60.bvh"
    encoded = write_bvh(path, m.joints, 60.0)
    back = load_motion(path, fps="native")
    assert back.fps == 60.0
    assert np.abs(back.joints - encoded).max() < 1e-3


def test_non_rigid_input(tmp_path: Path):
    m = motion("walk")
    noisy = m.joints + np.random.default_rng(1).normal(0.0, 0.01, m.joints.shape)
    path = tmp_path / "noisy.bvh"
    encoded = write_bvh(path, noisy, 30.0)
    assert bone_lengths(encoded).std(axis=0).max() < 1e-5
    assert np.linalg.norm(encoded - noisy, axis=-1).mean() < 0.02  # measured 1.5 cm
    assert np.allclose(encoded, rigid_joints(noisy))
    back = load_motion(path)
    assert np.abs(back.joints - encoded).max() < 1e-3


def test_rigid_joints_identity_and_idempotent():
    j = motion("jump").joints
    assert np.abs(rigid_joints(j) - j).max() < 1e-5
    noisy = j + np.random.default_rng(2).normal(0.0, 0.01, j.shape)
    r = rigid_joints(noisy)
    assert np.abs(rigid_joints(r) - r).max() < 1e-9
    assert np.allclose(bone_lengths(r).mean(axis=0), bone_lengths(noisy).mean(axis=0))
    assert np.array_equal(r[:, 0], noisy[:, 0].astype(np.float64))


def test_rigid_joints_zero_length_bone():
    j = motion("walk", num_frames=5).joints.astype(np.float64)
    j[2, 7] = j[2, 6]  # l_hand on l_wrist in one frame
    r = rigid_joints(j)
    assert np.isfinite(r).all()
    assert np.allclose(np.linalg.norm(r[:, 7] - r[:, 6], axis=-1).std(), 0.0, atol=1e-12)


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"])
def test_euler_decomposition(order: str):
    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(200, 3, 3)))
    q *= np.linalg.det(q)[:, None, None]  # proper rotations
    assert np.abs(_compose(_euler(q, order), order) - q).max() < 1e-12
    lock = _compose(np.array([[30.0, 90.0, 20.0], [10.0, -90.0, 40.0]]), order)  # gimbal lock
    assert np.abs(_compose(_euler(lock, order), order) - lock).max() < 1e-12
    # A steady spin about each axis comes out continuous (unwrapped past 180 degrees).
    spin = np.linspace(0.0, 700.0, 50)
    for n in range(3):
        angles = np.zeros((50, 3))
        angles[:, n] = spin
        out = _euler(_compose(angles, order), order)
        assert np.abs(np.diff(out, axis=0)).max() < 20.0


def test_hierarchy(tmp_path: Path):
    path = tmp_path / "walk.bvh"
    write_bvh(path, motion("walk", num_frames=3).joints, 30.0)
    text = path.read_text()
    assert text.startswith("HIERARCHY\nROOT pelvis\n")
    assert "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" in text
    assert "Frames: 3\nFrame Time: 0.03333333333\n" in text
    tracks = read_bvh(path)
    joints = [n for n, end in zip(tracks.names, tracks.meta["is_end_site"]) if not end]
    assert sorted(joints) == sorted(JOINT_NAMES + HELPERS)
    ends = [n for n, end in zip(tracks.names, tracks.meta["is_end_site"]) if end]
    leaves = ("head", "l_hand", "r_hand", "l_toe", "r_toe")
    assert sorted(ends) == sorted(f"{n}/End" for n in leaves)
    assert all(len(c) == 3 for n, c in zip(tracks.names, tracks.meta["channels"])
               if n in joints and n != "pelvis")


def test_parses_with_bvhio(tmp_path: Path):
    bvhio = pytest.importorskip("bvhio")
    m = motion("jump")
    path = tmp_path / "jump.bvh"
    encoded = write_bvh(path, m.joints, m.fps)
    container = bvhio.readAsBvh(str(path))
    assert container.FrameCount == m.num_frames
    assert container.FrameTime == pytest.approx(1 / 30)
    root = bvhio.readAsHierarchy(str(path))
    by_name = {j.Name: j for j, _, _ in root.layout()}
    assert len(by_name) == len(JOINT_NAMES) + len(HELPERS)
    for t in (0, 17, m.num_frames - 1):
        root.loadPose(t)
        pos = np.array([list(by_name[n].PositionWorld) for n in JOINT_NAMES]) * 0.01
        assert np.abs(pos - encoded[t]).max() < 1e-4  # bvhio computes in float32


def test_other_units_need_export_rig(tmp_path: Path):
    m = motion("walk", num_frames=10)
    path = tmp_path / "walk_m.bvh"
    encoded = write_bvh(path, m.joints, 30.0, units="m")
    with pytest.raises(RigError, match="no built-in rig"):
        load_motion(path)
    back = load_motion(path, rig=export_rig("m"))
    assert np.abs(back.joints - encoded).max() < 1e-3
    assert export_rig("cm").name == "motionprior"


@pytest.mark.parametrize("joints, match", [
    (np.zeros((10, 19, 3)), r"shape \(T, 20, 3\)"),
    (np.zeros((0, 20, 3)), r"T >= 1"),
    (np.zeros((20, 3)), r"shape"),
    (np.full((2, 20, 3), np.nan), "NaN or inf"),
    ([["a"]], "numeric"),
])
def test_bad_joints(tmp_path: Path, joints, match):
    with pytest.raises(MotionPriorError, match=match):
        write_bvh(tmp_path / "x.bvh", joints, 30.0)
    with pytest.raises(MotionPriorError):
        rigid_joints(joints)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("fps", [0, -30.0, float("nan"), float("inf"), True, "30"])
def test_bad_fps(tmp_path: Path, fps):
    with pytest.raises(MotionPriorError, match="fps"):
        write_bvh(tmp_path / "x.bvh", motion("walk", num_frames=2).joints, fps)


def test_bad_units_and_suffix(tmp_path: Path):
    j = motion("walk", num_frames=2).joints
    with pytest.raises(MotionPriorError, match="units"):
        write_bvh(tmp_path / "x.bvh", j, 30.0, units="furlong")
    with pytest.raises(MotionPriorError, match=r"\.bvh"):
        write_bvh(tmp_path / "x.txt", j, 30.0)


def test_unwritable_folder(tmp_path: Path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    target = blocker / "out.bvh"
    with pytest.raises(MotionPriorError, match="a_file"):
        write_bvh(target, motion("walk", num_frames=2).joints, 30.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_failed_write_leaves_no_temp_file(tmp_path: Path):
    (tmp_path / "taken.bvh").mkdir()  # a folder where the file should go: the rename fails
    with pytest.raises(MotionPriorError, match="taken.bvh"):
        write_bvh(tmp_path / "taken.bvh", motion("walk", num_frames=2).joints, 30.0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken.bvh"]
    assert not list((tmp_path / "taken.bvh").iterdir())
