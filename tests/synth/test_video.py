"""The synthetic video renderer: ground truth, occlusion, textures that move with the parts,
image effects, determinism, input checks and the mp4 writer."""

from dataclasses import replace

import cv2
import numpy as np
import pytest
import torch

from motionprior.body_parts import NUM_PARTS, PART_INDEX, PART_JOINTS, PART_NAMES
from motionprior.camera import project, to_camera
from motionprior.errors import MotionPriorError
from motionprior.skeleton import JOINT_INDEX as J
from motionprior.skeleton import JOINT_NAMES
from motionprior.synth import SyntheticVideo, generate_motion, render_video, write_video
from motionprior.synth.video import standing_height

SIZE = (120, 160)


def motion(kind="idle", seed=0, num_frames=20, **style):
    return generate_motion(kind, num_frames=num_frames, rng=np.random.default_rng(seed), **style)


@pytest.fixture(scope="module")
def idle():
    return motion("idle", heading_deg=0.0)


def test_part_tables():
    assert PART_NAMES == ("head", "torso", "l_upper_arm", "l_forearm", "l_hand", "l_thigh", "l_shin",
                          "l_foot", "r_upper_arm", "r_forearm", "r_hand", "r_thigh", "r_shin", "r_foot")
    assert NUM_PARTS == 14 and list(PART_JOINTS) == list(PART_NAMES)
    assert PART_JOINTS["head"] == ("neck", "head") and PART_JOINTS["torso"] == ("pelvis", "neck")
    assert PART_JOINTS["r_shin"] == ("r_knee", "r_ankle") and PART_INDEX["r_foot"] == 13
    assert all(a in JOINT_NAMES and b in JOINT_NAMES for a, b in PART_JOINTS.values())


def test_shapes_dtypes_and_points_are_the_camera_projection(idle):
    v = render_video(idle, theta=0.4, pitch=0.1, roll=-0.05, image_size=SIZE)
    T, (H, W) = idle.num_frames, SIZE
    assert isinstance(v, SyntheticVideo) and v.num_frames == T and v.image_size == SIZE
    assert v.frames.shape == (T, H, W, 3) and v.frames.dtype == np.uint8
    assert v.points2d.shape == (T, 20, 2) and v.points2d.dtype == np.float32
    assert v.visibility.shape == (T, 20) and v.visibility.dtype == bool
    assert v.part_depth.shape == (T, NUM_PARTS) and v.joint_depth.shape == (T, 20)
    assert v.part_labels.shape == (T, H, W) and v.part_labels.dtype == np.int8
    assert v.background.shape == (H, W, 3) and v.background.dtype == np.uint8
    assert v.offset.shape == (2,) and v.fps == idle.fps and v.theta == 0.4
    X = torch.from_numpy(idle.joints)
    uv = project(X, torch.tensor(v.theta), torch.tensor(v.scale), torch.from_numpy(v.offset),
                 v.pitch, v.roll)
    np.testing.assert_allclose(v.points2d, uv.numpy(), atol=1e-3)
    z = to_camera(X, torch.tensor(v.theta), v.pitch, v.roll)[..., 2].numpy()
    np.testing.assert_allclose(v.joint_depth, z, atol=1e-5)
    # part depth: the camera z of each limb's midpoint
    a, b = (J[n] for n in PART_JOINTS["l_forearm"])
    np.testing.assert_allclose(v.part_depth[:, PART_INDEX["l_forearm"]], 0.5 * (z[:, a] + z[:, b]), atol=1e-5)


def test_default_camera_frames_the_body(idle):
    v = render_video(idle, image_size=SIZE)
    assert standing_height(idle.joints) * v.scale == pytest.approx(0.75 * SIZE[0], rel=1e-4)
    assert v.points2d[:, J["pelvis"], 0].mean() == pytest.approx(SIZE[1] / 2, abs=0.01)
    assert (v.points2d[..., 0] > 0).all() and (v.points2d[..., 0] < SIZE[1]).all()
    assert (v.points2d[..., 1] > 0).all() and (v.points2d[..., 1] < SIZE[0]).all()
    assert render_video(idle, image_size=SIZE, body_height_px=60).scale == pytest.approx(v.scale * 60 / 90)
    given = render_video(idle, image_size=SIZE, scale=50.0, offset=(10.0, 20.0))
    assert given.scale == 50.0 and given.offset.tolist() == [10.0, 20.0]


def test_frontal_view_sees_most_points(idle):
    v = render_video(idle, theta=0.0, image_size=SIZE)
    assert v.visibility.mean() > 0.9


@pytest.mark.parametrize("theta, far, near", [(np.pi / 2, "l", "r"), (-np.pi / 2, "r", "l")])
def test_side_view_hides_the_far_side_behind_the_body(idle, theta, far, near):
    v = render_video(idle, theta=theta, image_size=SIZE)
    # the camera agrees on which side is far (larger camera z)
    assert (v.joint_depth[:, J[f"{far}_shoulder"]] > v.joint_depth[:, J[f"{near}_shoulder"]] + 0.2).all()
    for name in ("shoulder", "hip", "knee"):
        assert v.visibility[:, J[f"{far}_{name}"]].mean() < 0.2, name
    for name in ("shoulder", "elbow", "knee", "ankle"):
        assert v.visibility[:, J[f"{near}_{name}"]].mean() > 0.8, name
    # the torso covers the far shoulder's pixel or the near arm does
    u, w = np.rint(v.points2d[:, J[f"{far}_shoulder"]]).astype(int).T
    seen = v.part_labels[np.arange(idle.num_frames), w, u]
    assert np.isin(seen, [PART_INDEX["torso"], PART_INDEX[f"{near}_upper_arm"]]).mean() > 0.8


def test_points_outside_the_image_are_not_visible(idle):
    v = render_video(idle, image_size=SIZE, scale=100.0, offset=(-500.0, 60.0))
    assert not v.visibility.any()
    assert (v.part_labels == -1).all()
    np.testing.assert_array_equal(v.frames, np.broadcast_to(v.background, v.frames.shape))


def test_parts_are_painted_over_the_background(idle):
    v = render_video(idle, theta=0.2, image_size=SIZE)
    bg = v.background.astype(int)
    # exactly the background where no part is drawn, the body elsewhere
    off = v.part_labels < 0
    np.testing.assert_array_equal(v.frames[off], np.broadcast_to(bg, v.frames.shape)[off])
    assert set(np.unique(v.part_labels)) == set(range(-1, NUM_PARTS))
    for side in "lr":
        j = J[f"{side}_wrist"]
        assert v.visibility[:, j].all()
        u, w = np.rint(v.points2d[:, j]).astype(int).T
        diff = np.abs(v.frames[np.arange(idle.num_frames), w, u].astype(int) - bg[w, u]).sum(-1)
        assert (diff > 20).mean() > 0.8


def test_texture_moves_with_the_part(idle):
    shift_m, scale = 0.1, 100.0  # 10 pixels
    moved = replace(idle, joints=idle.joints + np.array([shift_m, 0.0, 0.0], np.float32))
    kw = dict(theta=0.0, scale=scale, offset=(140.0, 210.0), image_size=(240, 320))
    a, b = render_video(idle, **kw), render_video(moved, **kw)
    dx = int(round(shift_m * scale))
    np.testing.assert_allclose(b.points2d[..., 0] - a.points2d[..., 0], dx, atol=1e-3)
    for f in (0, idle.num_frames - 1):
        u, w = np.rint(0.5 * (a.points2d[f, J["chest"]] + a.points2d[f, J["pelvis"]])).astype(int)
        crop = a.frames[f, w - 12:w + 12, u - 6:u + 6].astype(float)
        assert (a.part_labels[f, w - 12:w + 12, u - 6:u + 6] == PART_INDEX["torso"]).all()
        same = b.frames[f, w - 12:w + 12, u - 6 + dx:u + 6 + dx].astype(float)
        stale = b.frames[f, w - 12:w + 12, u - 6:u + 6].astype(float)
        assert np.abs(same - crop).mean() < 1.0
        assert np.abs(stale - crop).mean() > 3.0  # the torso is textured, not flat
        assert crop.std(axis=(0, 1)).max() > 5.0


def test_left_and_right_parts_look_different(idle):
    v = render_video(idle, theta=0.0, image_size=SIZE)
    mean = {p: v.frames[v.part_labels == PART_INDEX[p]].mean(0)
            for p in ("l_thigh", "r_thigh", "l_upper_arm", "r_upper_arm")}
    assert np.abs(mean["l_thigh"] - mean["r_thigh"]).max() > 30
    assert np.abs(mean["l_upper_arm"] - mean["r_upper_arm"]).max() > 30


def test_effects_change_the_frames_and_seeds_reproduce(idle):
    kw = dict(theta=0.3, image_size=SIZE)
    clean = render_video(idle, **kw)
    np.testing.assert_array_equal(render_video(idle, **kw).frames, clean.frames)
    other = render_video(idle, seed=1, **kw)
    assert np.abs(other.background.astype(int) - clean.background).mean() > 10
    np.testing.assert_array_equal(other.points2d, clean.points2d)

    noisy = render_video(idle, noise=8.0, **kw)
    d = noisy.frames.astype(float) - clean.frames
    assert 5.0 < d.std() < 11.0 and abs(d.mean()) < 0.5
    np.testing.assert_array_equal(render_video(idle, noise=8.0, **kw).frames, noisy.frames)
    assert not np.array_equal(render_video(idle, noise=8.0, seed=2, **kw).frames, noisy.frames)

    blurred = render_video(idle, blur=2.0, **kw)
    grad = lambda x: np.abs(np.diff(x.astype(float), axis=2)).mean()  # noqa: E731
    assert grad(blurred.frames) < 0.6 * grad(clean.frames)
    assert abs(blurred.frames.astype(float).mean() - clean.frames.mean()) < 1.0

    lit = render_video(idle, lighting=0.3, **kw)
    np.testing.assert_array_equal(lit.frames[0], clean.frames[0])  # gain 1 at the start
    ratio = lit.frames[-1].astype(float).mean() / clean.frames[-1].mean()
    assert ratio > 1.1
    np.testing.assert_array_equal(lit.visibility, clean.visibility)


@pytest.mark.parametrize("kwargs, message", [
    (dict(image_size=(240,)), "image_size must be \\(H, W\\)"),
    (dict(image_size=(240, 0)), "image_size must be \\(H, W\\)"),
    (dict(image_size="240x320"), "image_size must be \\(H, W\\)"),
    (dict(noise=-1.0), "noise must be >= 0"),
    (dict(blur=-0.5), "blur must be >= 0"),
    (dict(lighting=1.5), "lighting must be < 1"),
    (dict(theta=float("nan")), "theta must be a finite number"),
    (dict(scale=-2.0), "scale must be positive"),
    (dict(scale=100.0, body_height_px=90.0), "scale or body_height_px, not both"),
    (dict(offset=(1.0, 2.0, 3.0)), "offset must be two finite pixel values"),
    (dict(seed=-1), "seed must be a non-negative integer"),
])
def test_bad_input_is_a_clear_error(idle, kwargs, message):
    with pytest.raises(MotionPriorError, match=message):
        render_video(idle.slice(0, 2), **kwargs)


def test_non_motion_is_a_clear_error(idle):
    with pytest.raises(MotionPriorError, match="expects a motionprior.Motion; got ndarray"):
        render_video(idle.joints)


def test_write_video_is_atomic_and_readable(tmp_path, idle):
    v = render_video(idle.slice(0, 6), image_size=(64, 96))
    out = write_video(tmp_path / "clips" / "idle.mp4", v.frames, fps=v.fps)
    assert out == tmp_path / "clips" / "idle.mp4" and out.stat().st_size > 0
    assert [p.name for p in out.parent.iterdir()] == ["idle.mp4"]
    cap = cv2.VideoCapture(str(out))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    assert len(frames) == 6 and frames[0].shape == (64, 96, 3)
    back = cv2.cvtColor(frames[0], cv2.COLOR_BGR2RGB).astype(float)
    assert np.abs(back - v.frames[0]).mean() < 12.0  # lossy, but the same picture, RGB order kept
    with pytest.raises(MotionPriorError, match="\\(T, H, W, 3\\) uint8"):
        write_video(tmp_path / "bad.mp4", v.frames.astype(np.float32), fps=30)
    with pytest.raises(MotionPriorError, match="fps must be positive"):
        write_video(tmp_path / "bad.mp4", v.frames, fps=0)
    with pytest.raises(MotionPriorError, match=".mp4"):
        write_video(tmp_path / "bad.avi", v.frames, fps=30)


def test_every_degradation_together_keeps_the_frame_shape():
    m = motion("walk", num_frames=20)
    v = render_video(m, theta=np.pi / 2, image_size=(240, 320), noise=3.0, blur=0.8, lighting=0.1)
    assert v.frames.shape == (20, 240, 320, 3) and v.frames.dtype == np.uint8
