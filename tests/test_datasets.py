import numpy as np
import pytest

from motionprior import Motion, MotionPriorError, load_motion
from motionprior.datasets import load_folder, split_by_subject


def _motion(subject, name, T=20, seed=0):
    j = np.random.default_rng(seed).normal(size=(T, 20, 3)).astype(np.float32)
    return Motion(j, fps=30.0, source=name, subject=subject, name=name)


def test_split_holds_out_whole_subjects():
    ms = [_motion(s, f"{s}_{i}") for s in "abcd" for i in range(3)]
    split = split_by_subject(ms, ["b"])
    assert {m.subject for m in split.val} == {"b"}
    assert "b" not in {m.subject for m in split.train}
    frac = split_by_subject(ms, val_fraction=0.5)
    assert len(frac.val_subjects) == 2
    assert not ({m.subject for m in frac.val} & {m.subject for m in frac.train})
    with pytest.raises(MotionPriorError, match="not in the data"):
        split_by_subject(ms, ["zz"])


def test_npz_roundtrip_and_folder(tmp_path):
    m = _motion("7", "07_01", T=40)
    m.save(tmp_path / "sub" / "07_01.npz")
    back = load_motion(tmp_path / "sub" / "07_01.npz", fps="native")
    np.testing.assert_array_equal(back.joints, m.joints)
    assert back.subject == "7" and back.fps == 30.0
    assert not list(tmp_path.rglob("*.tmp*"))
    ms = load_folder(tmp_path, progress=False)
    assert len(ms) == 1 and ms[0].num_frames == 40


def test_folder_skip_or_fail_on_bad_file(tmp_path):
    _motion("1", "01_01").save(tmp_path / "01_01.npz")
    (tmp_path / "02_01.npz").write_bytes(b"garbage")
    with pytest.raises(MotionPriorError, match="02_01.npz"):
        load_motion(tmp_path, on_error="raise", progress=False)
    with pytest.warns(UserWarning, match="02_01.npz"):
        ms = load_motion(tmp_path, on_error="warn", progress=False)
    assert [m.name for m in ms] == ["01_01"]


def test_resample_decimates_and_interpolates():
    m = _motion("1", "x", T=121)
    m = Motion(m.joints, fps=120.0)
    assert m.resample(30).num_frames == 31
    np.testing.assert_array_equal(m.resample(30).joints[1], m.joints[4])
    r = m.resample(50)
    assert r.fps == 50.0 and abs(r.num_frames - 51) <= 1
    np.testing.assert_allclose(r.joints[1], 0.6 * m.joints[2] + 0.4 * m.joints[3], atol=1e-5)
