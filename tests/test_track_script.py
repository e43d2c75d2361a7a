"""train/track.py end to end on its built-in synthetic default."""

import json
import sys
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "train"))


def test_track_script_writes_its_outputs(tmp_path):
    from track import run_track

    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        cfg = compose(config_name="track", overrides=[
            "synthetic.frames=6", f"out={tmp_path}", f"logger.log_dir={tmp_path}/tb", "progress=false"])
    tr = run_track(cfg)
    assert tr.num_frames == 6
    for name in ("track.npz", "track.json", "overlay.mp4"):
        assert (tmp_path / name).stat().st_size > 0
    doc = json.loads((tmp_path / "track.json").read_text())
    assert len(doc["frames"]) == 6 and doc["joint_names"][0] == "pelvis"
    z = np.load(tmp_path / "track.npz")
    assert np.allclose(z["points"], tr.points)
    assert list((tmp_path / "tb").iterdir())
    assert not list(tmp_path.glob(".*.tmp*"))
