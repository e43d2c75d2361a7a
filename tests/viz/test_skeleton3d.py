"""The 3D skeleton view: projection conventions, drawing where the joints project, the turntable
video and the summary figure."""

import cv2
import numpy as np
import pytest
import torch

from motionprior.camera import to_camera
from motionprior.errors import MotionPriorError
from motionprior.skeleton import JOINT_INDEX as J
from motionprior.skeleton import NUM_JOINTS
from motionprior.synth import generate_motion
from motionprior.viz import draw_skeleton_3d, project_view, save_figure, summary_figure, turntable_video
from motionprior.viz.overlay import _LEFT, _RIGHT
from motionprior.viz.skeleton3d import _BACKGROUND

SIZE = (120, 160)


@pytest.fixture(scope="module")
def walk():
    m = generate_motion("walk", num_frames=12, rng=np.random.default_rng(0))
    return to_camera(torch.as_tensor(m.joints), torch.tensor(0.5)).numpy()


def lit(img):
    return np.abs(img.astype(int) - np.array(_BACKGROUND)).sum(-1) > 60


def blob_centre(img, colour, tol=40):
    mask = np.abs(img.astype(int) - np.array(colour)).max(-1) < tol
    assert mask.any(), f"no pixel of colour {colour}"
    v, u = np.nonzero(mask)
    return u.mean(), v.mean()


def test_project_view_conventions():
    pts = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.4]])
    p = project_view(pts, 0.0, np.zeros(3), 100.0, SIZE)
    np.testing.assert_allclose(p[0], [80, 60])                 # centre -> image middle
    np.testing.assert_allclose(p[1], [110, 60])                # u grows with x
    np.testing.assert_allclose(p[2], [80, 80])                 # v grows with y (down)
    np.testing.assert_allclose(p[3], [80, 60])                 # depth is invisible at yaw 0
    q = project_view(pts, np.pi / 2, np.zeros(3), 100.0, SIZE)
    np.testing.assert_allclose(q[1], [80, 60], atol=1e-9)      # x offset is now depth
    assert abs(q[3, 0] - 80) == pytest.approx(40)              # z offset now across the image
    np.testing.assert_allclose(q[2], [80, 80], atol=1e-9)      # vertical is kept
    # a centre lands in the middle; elevation looks down: farther ground rises in the image
    c = np.array([1.0, 0.5, 3.0])
    np.testing.assert_allclose(project_view(c[None], 1.0, c, 50.0, SIZE), [[80, 60]])
    far, near = project_view(np.array([[0, 0, 1.0], [0, 0, -1.0]]), 0.0, np.zeros(3), 50.0, SIZE, 0.3)
    assert far[1] < near[1]
    with pytest.raises(MotionPriorError, match="centre"):
        project_view(pts, 0.0, np.zeros(2), 100.0, SIZE)


def test_draw_shape_dtype_and_background():
    img = draw_skeleton_3d(np.full((NUM_JOINTS, 3), np.nan), 0.0, SIZE)
    assert img.shape == (*SIZE, 3) and img.dtype == np.uint8
    assert (img == np.array(_BACKGROUND, np.uint8)).all()


def test_draws_at_projected_location():
    joints = np.full((NUM_JOINTS, 3), np.nan)
    joints[J["l_wrist"]] = [0.0, 0.0, 0.0]                     # at the centre
    joints[J["r_wrist"]] = [0.3, 0.2, 0.0]                     # 0.3 m right, 0.2 m down
    centre, scale = np.zeros(3), 100.0
    img = draw_skeleton_3d(joints, 0.0, SIZE, centre=centre, scale=scale, ground_y=0.5, elevation=0.0)
    assert img.shape == (*SIZE, 3) and img.dtype == np.uint8
    u, v = blob_centre(img, _LEFT)
    assert abs(u - 80) < 1.5 and abs(v - 60) < 1.5
    u, v = blob_centre(img, _RIGHT)
    assert abs(u - 110) < 1.5 and abs(v - 80) < 1.5
    # turned by 90 degrees the x offset becomes depth: the dot moves to the centre column
    img = draw_skeleton_3d(joints, np.pi / 2, SIZE, centre=centre, scale=scale, ground_y=0.5, elevation=0.0)
    u, v = blob_centre(img, _RIGHT, tol=120)                   # farther joints are drawn dimmer
    assert abs(u - 80) < 1.5 and abs(v - 80) < 1.5
    u, v = blob_centre(img, _LEFT)
    assert abs(u - 80) < 1.5 and abs(v - 60) < 1.5


def test_draw_full_pose_fits_and_grid(walk):
    img = draw_skeleton_3d(walk[0], 0.7, SIZE)
    mask = lit(img)
    assert mask.sum() > 200
    # default centre/scale keep every joint inside the image
    from motionprior.viz.skeleton3d import DEFAULT_ELEVATION, _fit
    centre, scale = _fit(walk[0], SIZE, DEFAULT_ELEVATION)
    p = project_view(walk[0], 0.7, centre, scale, SIZE, DEFAULT_ELEVATION)
    assert (p >= 0).all() and (p[:, 0] < SIZE[1]).all() and (p[:, 1] < SIZE[0]).all()
    # the head is drawn above the feet (y is down in the camera frame, and in the image)
    assert p[J["head"], 1] < p[J["l_ankle"], 1]
    with pytest.raises(MotionPriorError, match=r"\(20, 3\)"):
        draw_skeleton_3d(walk[0, :10], 0.0, SIZE)
    with pytest.raises(MotionPriorError, match="scale"):
        draw_skeleton_3d(walk[0], 0.0, SIZE, scale=-1.0)


def test_nearer_bones_drawn_on_top():
    joints = np.full((NUM_JOINTS, 3), np.nan)
    # two crossing bones: the left forearm near the camera, the right one far
    joints[J["l_elbow"]], joints[J["l_wrist"]] = [-0.3, 0.0, -0.2], [0.3, 0.0, -0.2]
    joints[J["r_elbow"]], joints[J["r_wrist"]] = [0.0, -0.3, 0.2], [0.0, 0.3, 0.2]
    img = draw_skeleton_3d(joints, 0.0, SIZE, centre=np.zeros(3), scale=100.0, ground_y=1.0, elevation=0.0)
    crossing = img[60, 80].astype(int)
    assert np.abs(crossing - np.array(_LEFT)).max() < 40
    # seen from behind, the right forearm is the nearer one
    img = draw_skeleton_3d(joints, np.pi, SIZE, centre=np.zeros(3), scale=100.0, ground_y=1.0, elevation=0.0)
    assert np.abs(img[60, 80].astype(int) - np.array(_RIGHT)).max() < 40


def test_turntable_video(walk):
    T = walk.shape[0]
    frames = np.random.default_rng(0).integers(0, 255, (T, 60, 80, 3), dtype=np.uint8)
    out = turntable_video(frames, walk, degrees_per_frame=30.0)
    assert out.shape == (T, 60, 80 + 60, 3) and out.dtype == np.uint8
    np.testing.assert_array_equal(out[:, :, :80], frames)
    panels = out[:, :, 80:]
    assert all(lit(p).sum() > 50 for p in panels)
    assert not np.array_equal(panels[0], panels[1])
    wide = turntable_video(frames[:2], walk[:2], panel_width=100)
    assert wide.shape == (2, 60, 180, 3)
    with pytest.raises(MotionPriorError, match="frames"):
        turntable_video(frames[:3], walk)
    with pytest.raises(MotionPriorError, match="uint8"):
        turntable_video(frames.astype(np.float32), walk)


def test_turntable_fixed_centre(walk):
    """A still pose turned round stays inside the panel and spins about a fixed point."""
    still = np.repeat(walk[:1], 8, 0)
    frames = np.zeros((8, 64, 64, 3), np.uint8)
    out = turntable_video(frames, still, degrees_per_frame=45.0)[:, :, 64:]
    cols = [np.nonzero(lit(p[20:]).any(0))[0] for p in out]  # below the label
    mids = [0.5 * (c.min() + c.max()) for c in cols]
    assert max(mids) - min(mids) < 20


def test_summary_figure_and_save(walk, tmp_path):
    T = walk.shape[0]
    rng = np.random.default_rng(0)
    std = 0.02 * rng.random((T, NUM_JOINTS))
    pts = rng.random((T, NUM_JOINTS, 2)) * 100
    pts[3, 4] = np.nan
    conf = rng.random((T, NUM_JOINTS))
    fig = summary_figure(walk, std, pts, conf, 30.0)
    assert len(fig.axes) == 6                                  # 5 panels + confidence twin axis
    assert len(summary_figure(walk, None, None, None, 30.0).axes) == 5
    assert len(summary_figure(walk, std, None, None, 30.0).axes) == 5
    path = save_figure(fig, tmp_path / "out" / "summary.png")
    img = cv2.imread(str(path))
    assert img is not None and img.ndim == 3 and img.shape[0] > 100
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["summary.png"]


@pytest.mark.parametrize("kwargs, match", [
    (dict(joints3d=np.zeros((5, 20, 2))), "joints3d"),
    (dict(joint_std=np.zeros((4, 20))), "joint_std"),
    (dict(points2d=np.zeros((5, 20, 3))), "points2d"),
    (dict(confidence=np.zeros((5, 19))), "confidence"),
    (dict(fps=0.0), "fps"),
])
def test_summary_bad_shapes(kwargs, match):
    args = dict(joints3d=np.zeros((5, 20, 3)), joint_std=None, points2d=None, confidence=None, fps=30.0)
    args.update(kwargs)
    with pytest.raises(MotionPriorError, match=match):
        summary_figure(**args)


def test_save_figure_rejects_non_figure(tmp_path):
    with pytest.raises(MotionPriorError, match="Figure"):
        save_figure(object(), tmp_path / "x.png")
