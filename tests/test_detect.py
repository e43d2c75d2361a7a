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
