"""Reading video files and image folders frame by frame (motionprior.io.video)."""

import cv2
import numpy as np
import pytest

from motionprior.errors import MotionPriorError
from motionprior.io.video import read_frame, read_video, write_video


def _frames(n=6, h=48, w=64):
    """Frames that differ: frame i is a flat grey of level 30 * i, so decoding order shows."""
    return np.stack([np.full((h, w, 3), 30 * i, np.uint8) for i in range(n)])


def test_read_frame_of_a_video_is_the_same_frame_read_video_gives(tmp_path):
    path = write_video(tmp_path / "clip.mp4", _frames(), fps=25)
    frames, fps = read_video(path)
    assert frames.shape == (6, 48, 64, 3) and fps == pytest.approx(25)
    for i in (0, 3, 5):
        np.testing.assert_array_equal(read_frame(path, i), frames[i])
        assert abs(float(frames[i].mean()) - 30 * i) < 6  # lossy codec, same order
    assert read_video(path, max_frames=2)[0].shape[0] == 2
    with pytest.raises(MotionPriorError, match="frame 9 asked for, but it has only 6 frames"):
        read_frame(path, 9)


def test_an_image_folder_reads_like_a_video(tmp_path):
    for i, f in enumerate(_frames(3)):
        cv2.imwrite(str(tmp_path / f"{i:03d}.png"), f)
    frames, fps = read_video(tmp_path)
    assert frames.shape == (3, 48, 64, 3) and fps == 30.0
    np.testing.assert_array_equal(read_frame(tmp_path, 2), frames[2])
    assert int(read_frame(tmp_path, 2)[0, 0, 0]) == 60


def test_bad_video_paths_get_clear_errors(tmp_path):
    with pytest.raises(MotionPriorError, match="none.mp4: no such file or folder"):
        read_frame(tmp_path / "none.mp4", 0)
    junk = tmp_path / "junk.mp4"
    junk.write_text("not a video")
    with pytest.raises(MotionPriorError, match="junk.mp4"):
        read_video(junk)
    (tmp_path / "empty").mkdir()
    with pytest.raises(MotionPriorError, match="holds no .png/.jpg frames"):
        read_frame(tmp_path / "empty", 0)
