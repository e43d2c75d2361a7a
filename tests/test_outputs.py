import pytest

from motionprior import MotionPriorError
from motionprior.outputs import check_writable, make_output_folder


def test_check_writable_creates_nothing(tmp_path):
    out = tmp_path / "a" / "b"
    assert check_writable(out) == out
    assert not (tmp_path / "a").exists()
    assert list(tmp_path.iterdir()) == []          # the probe file is gone too
    assert make_output_folder(out).is_dir()
    assert check_writable(out) == out              # an existing folder passes


def test_check_writable_refuses_a_path_under_a_file(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub" / "deeper"):
        with pytest.raises(MotionPriorError, match="cannot be written: .*file is not a folder"):
            check_writable(out)
    assert blocker.read_text() == "x"
