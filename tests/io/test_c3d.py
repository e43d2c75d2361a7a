"""C3D reader: labels, units, rate, missing markers and gap filling, and the HDM05 take
compared with its AMC."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from motionprior.errors import MotionFormatError, MotionPriorError
from motionprior.io.asf_amc import read_asf_amc
from motionprior.io.c3d import check_missing, clean_labels, fill_gaps, read_c3d
from motionprior.io.rig import apply_rig, detect_rig, load_rig
from motionprior.skeleton import JOINT_INDEX, JOINT_NAMES, LR_SWAP


def _write_c3d(path: Path, points: np.ndarray, labels, rate=100.0, units="mm",
               residuals: np.ndarray | None = None) -> Path:
    """Write ``points`` ``(T, K, 3)`` (NaN = missing) with ezc3d."""
    ezc3d = pytest.importorskip("ezc3d")
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = [units]
    data = np.ones((4, points.shape[1], points.shape[0]))
    data[:3] = points.transpose(2, 1, 0)
    c3d["data"]["points"] = data
    if residuals is not None:
        c3d["data"]["meta_points"] = {"residuals": residuals.T[None]}
    c3d.write(str(path))
    return path


def _ramp(n_frames=20, n_markers=3) -> np.ndarray:
    """Markers moving linearly, so interpolation is exact: ``(T, K, 3)`` in mm."""
    t = np.arange(n_frames, dtype=float)[:, None, None]
    k = np.arange(n_markers, dtype=float)[None, :, None]
    return 100.0 + 10.0 * t + 1000.0 * k + np.array([0.0, 1.0, 2.0])


# ------------------------------------------------------------------------------------------
# synthetic files


def test_labels_rate_units_positions(tmp_path):
    points = _ramp()
    path = _write_c3d(tmp_path / "take.c3d", points, ["Anna:LFHD", " RFHD ", "C7"], rate=100.0, units="mm")
    tracks = read_c3d(path)
    assert tracks.names == ["LFHD", "RFHD", "C7"]
    assert tracks.fps == 100.0
    assert tracks.meta["units"] == "mm"
    assert tracks.meta["labels"][0] == "Anna:LFHD"
    assert tracks.positions.shape == (20, 3, 3)
    np.testing.assert_allclose(tracks.positions, points, rtol=1e-6)
    assert not tracks.meta["missing"].any()


def test_short_gaps_are_interpolated(tmp_path):
    points = _ramp()
    gappy = points.copy()
    gappy[5:8, 0] = np.nan      # 3 frames: ezc3d writes NaN as an invalid point
    gappy[10, 1] = 0.0          # some writers mark a missing point as (0, 0, 0)
    residuals = np.zeros((20, 3))
    residuals[12:14, 2] = -1.0  # a negative residual marks the point invalid
    path = _write_c3d(tmp_path / "take.c3d", gappy, ["A", "B", "C"], residuals=residuals)
    tracks = read_c3d(path)
    np.testing.assert_allclose(tracks.positions, points, rtol=1e-6)
    assert tracks.meta["missing"].sum() == 3 + 1 + 2
    assert tracks.meta["missing"][5:8, 0].all() and tracks.meta["missing"][12:14, 2].all()


def test_gaps_at_the_ends_are_held(tmp_path):
    points = _ramp()
    gappy = points.copy()
    gappy[:2, 0] = np.nan
    gappy[-3:, 1] = np.nan
    tracks = read_c3d(_write_c3d(tmp_path / "take.c3d", gappy, ["A", "B", "C"]))
    np.testing.assert_allclose(tracks.positions[:2, 0], points[[2, 2], 0], rtol=1e-6)
    np.testing.assert_allclose(tracks.positions[-3:, 1], points[[-4] * 3, 1], rtol=1e-6)


def test_long_gap_stays_missing_and_is_reported(tmp_path):
    points = _ramp(n_frames=100)
    points[30:60, 1] = np.nan  # 0.3 s at 100 fps: longer than the default 0.2 s
    path = _write_c3d(tmp_path / "take.c3d", points, ["A", "LKNE", "C"])
    tracks = read_c3d(path)
    assert np.isnan(tracks.positions[30:60, 1]).all()
    check_missing(tracks, ["A", "C", "NOT_IN_FILE"])  # other markers are fine
    with pytest.raises(MotionFormatError) as err:
        check_missing(tracks, ["A", "LKNE"])
    message = str(err.value)
    assert "take.c3d" in message and "'LKNE'" in message
    assert "30 of 100 frames" in message and "30 frames (30-59)" in message
    assert err.value.frame == 30
    with pytest.raises(MotionFormatError, match="'LKNE'"):
        read_c3d(path, required=["LKNE"])
    assert not np.isnan(read_c3d(path, max_gap_s=0.5).positions).any()


def test_too_many_short_gaps(tmp_path):
    points = _ramp(n_frames=50)
    points[::3, 0] = np.nan  # every third frame: each gap is short but 34% of frames miss it
    path = _write_c3d(tmp_path / "take.c3d", points, ["A", "B", "C"])
    tracks = read_c3d(path)
    assert not np.isnan(tracks.positions).any()
    with pytest.raises(MotionFormatError, match=r"'A' is missing in 17 of 50 frames \(34%"):
        check_missing(tracks, ["A"])
    check_missing(tracks, ["A"], max_missing=0.5)


def test_marker_never_seen(tmp_path):
    points = _ramp()
    points[:, 2] = np.nan
    tracks = read_c3d(_write_c3d(tmp_path / "take.c3d", points, ["A", "B", "C"]))
    assert np.isnan(tracks.positions[:, 2]).all()
    with pytest.raises(MotionFormatError, match="'C' is missing in 20 of 20"):
        check_missing(tracks, ["C"])


def test_fill_gaps_unit():
    x = np.arange(10.0)[:, None, None] * np.ones((1, 1, 3))
    gappy = x.copy()
    gappy[3:5] = np.nan
    gappy[8:] = np.nan
    np.testing.assert_allclose(fill_gaps(gappy, max_gap=2)[:8], x[:8])
    np.testing.assert_allclose(fill_gaps(gappy, max_gap=2)[8:], x[[7, 7]])
    assert np.isnan(fill_gaps(gappy, max_gap=1)[3:5]).all()


def test_clean_labels():
    assert clean_labels(["A:LKNE", " RKNE ", "", "B:LKNE", "x:y:C7"]) == ["LKNE", "RKNE", "*2", "B:LKNE", "C7"]


def test_missing_ezc3d_is_a_clear_error(tmp_path, monkeypatch):
    path = tmp_path / "take.c3d"
    path.write_bytes(b"\x02\x50" + bytes(510))
    monkeypatch.setitem(sys.modules, "ezc3d", None)  # makes "import ezc3d" fail
    with pytest.raises(MotionPriorError, match="pip install ezc3d"):
        read_c3d(path)


def test_corrupt_file(tmp_path):
    pytest.importorskip("ezc3d")
    path = tmp_path / "broken.c3d"
    path.write_bytes(b"not a c3d file at all" * 10)
    with pytest.raises(MotionFormatError, match="broken.c3d"):
        read_c3d(path)


def test_missing_file(tmp_path):
    with pytest.raises(MotionPriorError, match="no such file"):
        read_c3d(tmp_path / "nope.c3d")


# ------------------------------------------------------------------------------------------
# real data: the HDM05 take (MOTIONPRIOR_DATA)

TAKE = "mocap/hdm05/HDM_dg_06-03_03_120"


def _c3d_joints(root: Path) -> np.ndarray:
    pytest.importorskip("ezc3d")
    tracks = read_c3d(root / f"{TAKE}.c3d", required=load_rig("hdm05_c3d").required_names)
    return apply_rig(tracks, load_rig("hdm05_c3d")).astype(np.float64)


def test_real_c3d_reads(shared_data):
    pytest.importorskip("ezc3d")
    tracks = read_c3d(shared_data / f"{TAKE}.c3d")
    assert tracks.positions.shape == (202, 44, 3)
    assert tracks.fps == 120.0 and tracks.meta["units"] == "mm"
    # 41 labelled Plug-in-Gait-style markers plus 3 unlabelled ones ("*0".."*2").
    assert tracks.names[:3] == ["*0", "*1", "*2"]
    assert {"LFHD", "C7", "LSHO", "LWRA", "LFWT", "LKNE", "LANK", "LTOE", "RMT5"} <= set(tracks.names)
    assert not tracks.meta["missing"].any()
    assert detect_rig(tracks.names, tracks.path).name == "hdm05_c3d"
    # Z is up: the head markers are highest, the toe markers lowest.
    z = tracks.positions[..., 2].mean(axis=0)
    idx = tracks.names.index
    assert z[idx("LFHD")] > 1500 > z[idx("LFWT")] > 800 > z[idx("LKNE")] > 300 > z[idx("LTOE")]


def test_real_c3d_maps_to_a_plausible_body(shared_data):
    joints = _c3d_joints(shared_data)
    j = JOINT_INDEX
    assert np.isfinite(joints).all()
    height = np.median(joints[:, j["head"], 1] - joints[:, [j["l_toe"], j["r_toe"]], 1].min(axis=1))
    assert 1.3 < height < 1.9, height
    left = joints[:, j["l_shoulder"]] - joints[:, j["r_shoulder"]]
    forward = joints[:, [j["l_toe"], j["r_toe"]]].mean(1) - joints[:, [j["l_ankle"], j["r_ankle"]]].mean(1)
    assert np.mean(np.einsum("ti,ti->t", left, np.cross([0.0, 1.0, 0.0], forward)) > 0) > 0.95


def _fit_yaw(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Rotation about Y and translation that best map points ``a`` ``(N, 3)`` onto ``b``."""
    a0, b0 = a.mean(0), b.mean(0)
    da, db = a - a0, b - b0
    theta = np.arctan2((da[:, 2] * db[:, 0] - da[:, 0] * db[:, 2]).sum(),
                       (da[:, 0] * db[:, 0] + da[:, 2] * db[:, 2]).sum())
    c, s = np.cos(theta), np.sin(theta)
    rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return rot, b0 - rot @ a0, float(np.degrees(theta))


def test_real_c3d_agrees_with_the_amc_of_the_same_take(shared_data):
    markers = _c3d_joints(shared_data)
    amc = apply_rig(read_asf_amc(shared_data / f"{TAKE}.amc"), load_rig("cmu_asf")).astype(np.float64)
    assert amc.shape == markers.shape  # the same 202 frames
    # HDM05's AMC world is the C3D's turned 90 degrees about the vertical; fit that turn and a
    # shift on all points and frames (4 parameters for 202 x 20 points).
    rot, shift, yaw = _fit_yaw(amc.reshape(-1, 3), markers.reshape(-1, 3))
    assert abs(yaw - 90.0) < 2.0 and np.linalg.norm(shift) < 0.1
    aligned = amc @ rot.T + shift
    dist = np.linalg.norm(aligned - markers, axis=-1)  # (T, 20) metres
    per_joint = dist.mean(axis=0)
    print("\nHDM05 AMC vs C3D markers, mean distance per body point (cm), yaw %.2f deg" % yaw)
    for name, d in zip(JOINT_NAMES, per_joint):
        print(f"  {name:11s} {100 * d:6.1f}")
    print(f"  {'all':11s} {100 * dist.mean():6.1f}")
    # Skin markers sit 3-8 cm from the joint centres the ASF fit estimates (lateral knee, ankle
    # and elbow markers half a joint width out, the acromion marker above the shoulder, waist
    # markers above the hip joint, the head band above the skull base); measured 2-12 cm.
    assert per_joint.max() < 0.15
    assert dist.mean() < 0.09
    # Left and right agree: swapping sides puts limbs a hip or shoulder width away.
    swapped = np.linalg.norm(aligned[:, list(LR_SWAP)] - markers, axis=-1)
    assert swapped.mean() > 3 * dist.mean()
