"""Pickled .npz members are read as numpy data, and nothing else runs."""

import os

import numpy as np
import pytest

from motionprior import MotionPriorError
from motionprior.io.pickled_npz import read_npz


def test_dicts_lists_and_arrays_round_trip(tmp_path):
    p = tmp_path / "a.npz"
    kp = np.arange(2 * 17 * 2, dtype=np.float32).reshape(2, 17, 2)
    ragged = np.empty(2, dtype=object)
    ragged[0], ragged[1] = [], np.ones((1, 4, 17))
    np.savez_compressed(p, positions_2d={"clip": {"custom": [kp]}}, ragged=ragged,
                        fortran=np.asfortranarray(np.arange(6.0).reshape(2, 3)), meta={"w": 320, "name": "clip"})
    d = read_npz(p)
    np.testing.assert_array_equal(d["positions_2d"].item()["clip"]["custom"][0], kp)
    assert d["ragged"][0] == [] and d["ragged"][1].shape == (1, 4, 17)
    np.testing.assert_array_equal(d["fortran"], np.arange(6.0).reshape(2, 3))
    assert d["meta"].item() == {"w": 320, "name": "clip"}


class _RunsCode:
    def __reduce__(self):
        return (os.system, ("touch PWNED",))


def test_a_pickle_that_would_run_code_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = tmp_path / "evil.npz"
    np.savez(p, a=np.array([_RunsCode()], dtype=object))
    with pytest.raises(MotionPriorError, match=r"asks for (posix|nt)\.system"):
        read_npz(p)
    assert not (tmp_path / "PWNED").exists()


def test_files_that_are_not_npz_are_refused(tmp_path):
    with pytest.raises(MotionPriorError, match="no such file"):
        read_npz(tmp_path / "none.npz")
    (tmp_path / "bad.npz").write_text("hello")
    with pytest.raises(MotionPriorError, match="not an .npz file"):
        read_npz(tmp_path / "bad.npz")
