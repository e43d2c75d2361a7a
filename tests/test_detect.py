"""The optional MediaPipe detector: runs where mediapipe installs, clear error where it does not."""

import json

import numpy as np
import pytest

from motionprior.errors import MotionPriorError
from tests.conftest import JHMDB_CLIP


def test_missing_mediapipe_gives_a_clear_error(monkeypatch):
    import builtins

    import motionprior.detect as det

    real = builtins.__import__

    def fake(name, *a, **k):
        if name.startswith("mediapipe"):
            raise ImportError("No module named 'mediapipe'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    assert not det.detector_available()
    with pytest.raises(MotionPriorError, match=r"motionprior\[detect\]"):
        det.detect_video(np.zeros((1, 32, 32, 3), np.uint8))


def test_detector_matches_the_shipped_pseudo_labels_and_writes_an_init(jhmdb_clip, tmp_path):
    pytest.importorskip("mediapipe", reason="mediapipe is not installed (pip install 'motionprior[detect]')")
    from motionprior.cli import main as cli
    from motionprior.detect import detect_video
    from motionprior.io.keypoints2d import load_mediapipe_json

    clip = jhmdb_clip
    kp = detect_video(clip / "frames")
    ref = load_mediapipe_json(clip / "pseudo_labels" / f"{JHMDB_CLIP}.mediapipe_pose_full.json")
    assert kp.points.shape == ref.points.shape == (40, 20, 2)
    d = np.linalg.norm(kp.points - ref.points, axis=-1)
    assert np.nanmedian(d) < 3.0, np.nanmedian(d)
    assert cli(["detect", str(clip / "frames"), "--out", str(tmp_path), "--quiet"]) == 0
    init = json.loads((tmp_path / "init.json").read_text())
    assert init["frame"] == 0 and len(init["points"]) >= 10


def test_a_person_box_is_checked_against_the_frame():
    from motionprior.detect import check_box

    assert check_box((10, 20, 110, 220), (240, 320)).tolist() == [10.0, 20.0, 110.0, 220.0]
    assert check_box([-50, -50, 100, 100], (240, 320)).tolist() == [-50.0, -50.0, 100.0, 100.0]  # partly outside
    for bad, msg in [((1, 2, 3), "x0,y0,x1,y1"), ((10, 20, 5, 220), "x0 < x1"), ((10, 20, 110, float("nan")), "x0,y0"),
                     ("abc", "x0,y0"), ((400, 0, 500, 100), "overlap the 320x240"), ((0, 0, 10, 100), "10 x 100")]:
        with pytest.raises(MotionPriorError, match=msg):
            check_box(bad, (240, 320))


def test_the_crop_follows_the_visible_landmarks():
    from motionprior.detect import follow_box

    lm = np.zeros((33, 3))
    lm[:, 0], lm[:, 1], lm[:, 2] = np.linspace(300, 340, 33), np.linspace(100, 300, 33), 1.0
    box = follow_box(lm, (480, 640), margin=0.25)
    assert box.tolist() == [170.0, 50.0, 470.0, 350.0]  # a 300 px square on the 200 px tall person
    lm[5:, 2] = 0.2  # landmarks MediaPipe barely sees do not steer the crop
    small = follow_box(lm, (480, 640), margin=0.25)
    assert (small[2] - small[0]) < 100
    lm[3:, 2] = 0.2
    assert follow_box(lm, (480, 640)) is None  # too few visible to place a crop
    lm[:, 2] = 1.0
    lm[:, 0] += 300  # near the right edge: clipped to the frame
    assert follow_box(lm, (480, 640))[2] == 640.0


def test_detect_rejects_a_malformed_box_before_reading_the_video(tmp_path, capsys):
    from motionprior.cli import main as cli

    assert cli(["detect", str(tmp_path / "none.mp4"), "--out", str(tmp_path / "o"), "--box", "1,2,3"]) == 2
    assert "--box must be four numbers" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    from motionprior.io.video import write_video

    video = write_video(tmp_path / "short.mp4", np.zeros((3, 32, 48, 3), np.uint8), 30.0)
    assert cli(["detect", str(video), "--out", str(tmp_path / "o"), "--frame", "5", "--box", "0,0,40,30"]) == 2
    err = capsys.readouterr().err
    assert "--frame 5 is outside" in err and "3 frames" in err
    assert not (tmp_path / "o").exists()


def test_a_box_picks_the_person_to_detect(shared_data):
    """sports2d: MediaPipe alone follows the man on the box; a box at frame 80 picks the
    woman walking across, and the crop follows her."""
    pytest.importorskip("mediapipe", reason="mediapipe is not installed (pip install 'motionprior[detect]')")
    from motionprior.detect import detect_video
    from motionprior.io.keypoints2d import load_mediapipe_json
    from motionprior.io.video import read_video
    from motionprior.skeleton import JOINT_INDEX

    clip = shared_data / "video" / "sports2d_demo"
    if not (clip / "demo.mp4").is_file():
        pytest.skip(f"{clip / 'demo.mp4'} is missing")
    frames, _ = read_video(clip / "demo.mp4", max_frames=121)
    kp = detect_video(frames, box=(1050, 480, 1450, 994), start=80)
    pelvis = kp.points[:, JOINT_INDEX["pelvis"]]
    assert np.isnan(kp.points[:80]).all()
    assert 1150 < pelvis[80, 0] < 1300 and 650 < pelvis[80, 1] < 800
    assert np.isfinite(pelvis[80:]).all()
    assert (np.diff(pelvis[80:, 0]) < 5).all() and pelvis[120, 0] < pelvis[80, 0] - 300  # walking left
    man = load_mediapipe_json(clip / "pseudo_labels" / "demo.mediapipe_pose_full.json").points[80:121, JOINT_INDEX["pelvis"]]
    assert (np.linalg.norm(man - pelvis[80:], axis=-1) > 300).all()
