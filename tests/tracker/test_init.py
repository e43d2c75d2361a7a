"""The tracker's init file: reading, validation, filling missing points, the picture, the command."""

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from motionprior.errors import MotionPriorError
from motionprior.io.keypoints2d import Keypoints2D, load_mediapipe_json
from motionprior.skeleton import JOINT_INDEX, JOINT_NAMES
from motionprior.tracker import (
    TEMPLATE_POSE, InitPose, complete_pose, draw_init, init_from_array, init_from_keypoints,
    read_init, write_init,
)
from motionprior.tracker.make_init import main, parse_points

J = JOINT_INDEX
from tests.conftest import JHMDB_CLIP as CLIP


def _similar(points, scale=180.0, angle=0.3, shift=(150.0, 40.0)):
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    return scale * points @ R.T + np.asarray(shift)


def _write(tmp_path, content, name="init.json"):
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


# --- reading and writing ------------------------------------------------------------------------

def test_round_trip(tmp_path):
    pts = np.full((20, 2), np.nan)
    pts[J["pelvis"]] = (160.25, 120.5)
    pts[J["l_wrist"]] = (201.0, 99.125)
    pts[J["head"]] = (158.0, 40.0)
    path = write_init(tmp_path / "sub" / "init.json", pts, frame=7)
    data = json.loads(path.read_text())
    assert data["frame"] == 7 and set(data["points"]) == {"pelvis", "l_wrist", "head"}
    init = read_init(path, image_size=(240, 320))
    assert isinstance(init, InitPose) and init.frame == 7 and init.source == str(path)
    np.testing.assert_allclose(init.points, pts, atol=1e-3)  # written to 0.001 px
    assert init.given.tolist() == [not np.isnan(p) for p in pts[:, 0]]
    assert not init.points.flags.writeable
    assert not list(tmp_path.joinpath("sub").glob(".*"))  # no temp file left behind
    # the dict form and the array form give the same pose
    np.testing.assert_array_equal(read_init(data).points, init.points)
    np.testing.assert_array_equal(init_from_array(init.points, frame=7).points, init.points)
    assert init.to_dict() == read_init(init.to_dict()).to_dict()


def test_full_precision_points_survive_to_a_millipixel(tmp_path):
    pts = _similar(TEMPLATE_POSE)
    init = read_init(write_init(tmp_path / "i.json", pts))
    assert init.given.all()
    np.testing.assert_allclose(init.points, pts, atol=5e-4)


@pytest.mark.parametrize("content, message", [
    ({"frame": 0, "points": {"pelvis": [1, 2], "left_wrist": [3, 4]}}, r"unknown point name 'left_wrist'; valid names are \['pelvis'"),
    ({"frame": 0, "points": {"pelvis": [float("nan"), 2]}}, "point 'pelvis' must be finite"),
    ({"frame": 0, "points": {"neck": [1, float("inf")]}}, "point 'neck' must be finite"),
    ({"frame": -1, "points": {"pelvis": [1, 2]}}, "'frame' must be a non-negative integer"),
    ({"frame": 1.5, "points": {"pelvis": [1, 2]}}, "'frame' must be a non-negative integer"),
    ({"frame": True, "points": {"pelvis": [1, 2]}}, "'frame' must be a non-negative integer"),
    ({"points": {"pelvis": [1, 2]}}, "missing key 'frame'"),
    ({"frame": 0}, "missing key 'points'"),
    ({"frame": 0, "points": {}}, "'points' is empty"),
    ({"frame": 0, "points": [[1, 2]]}, "'points' must be an object"),
    ({"frame": 0, "points": {"pelvis": [1, 2, 3]}}, r"point 'pelvis' must be \[u, v\]"),
    ({"frame": 0, "points": {"pelvis": ["1", 2]}}, r"point 'pelvis' must be \[u, v\]"),
    ([1, 2], "expected a JSON object"),
])
def test_validation_errors_name_the_file(tmp_path, content, message):
    path = _write(tmp_path, content)
    with pytest.raises(MotionPriorError, match=message) as err:
        read_init(path)
    assert str(path) in str(err.value)


def test_point_outside_the_image(tmp_path):
    path = _write(tmp_path, {"frame": 0, "points": {"pelvis": [160, 120], "l_toe": [100, 250]}})
    read_init(path)  # no size given: no bounds check
    with pytest.raises(MotionPriorError, match=r"'l_toe' = \[100, 250\] is outside the 320 x 240") as err:
        read_init(path, image_size=(240, 320))
    assert str(path) in str(err.value)
    with pytest.raises(MotionPriorError, match="image_size"):
        read_init(path, image_size=(240,))


def test_missing_file_and_bad_json(tmp_path):
    with pytest.raises(MotionPriorError, match="init file not found"):
        read_init(tmp_path / "nope.json")
    path = _write(tmp_path, '{"frame": 0, "points": {"pelvis": [1, 2]')
    with pytest.raises(MotionPriorError, match="not valid JSON") as err:
        read_init(path)
    assert str(path) in str(err.value)


def test_array_validation():
    with pytest.raises(MotionPriorError, match=r"shape \(20, 2\)"):
        init_from_array(np.zeros((19, 2)))
    bad = np.full((20, 2), np.nan)
    bad[J["neck"]] = (1.0, np.nan)
    with pytest.raises(MotionPriorError, match="'neck' has one NaN coordinate"):
        init_from_array(bad)
    with pytest.raises(MotionPriorError, match="every point is NaN"):
        init_from_array(np.full((20, 2), np.nan))
    pts = np.full((20, 2), np.nan)
    pts[J["head"]] = (-3.0, 10.0)
    with pytest.raises(MotionPriorError, match="'head' = \\[-3, 10\\] is outside"):
        init_from_array(pts, image_size=(240, 320))
    with pytest.raises(MotionPriorError, match="'frame' must be a non-negative integer"):
        init_from_array(np.zeros((20, 2)), frame=-2)
    with pytest.raises(MotionPriorError, match="'frame' must be a non-negative integer"):
        write_init("unused.json", np.zeros((20, 2)), frame=-2)


# --- completing a partial pose ------------------------------------------------------------------

def test_template_is_a_person_facing_the_camera():
    t = TEMPLATE_POSE
    assert t.shape == (20, 2) and np.isfinite(t).all()
    assert t[:, 1].min() >= 0 and t[:, 1].max() <= 1  # body height 1, v down
    assert t[J["head"], 1] < t[J["neck"], 1] < t[J["chest"], 1] < t[J["pelvis"], 1] < t[J["l_knee"], 1] < t[J["l_ankle"], 1]
    for part in ("shoulder", "elbow", "wrist", "hand", "hip", "knee", "ankle", "toe"):
        assert t[J[f"l_{part}"], 0] > 0 > t[J[f"r_{part}"], 0]  # her left on the image right
        np.testing.assert_allclose(t[J[f"l_{part}"]], t[J[f"r_{part}"]] * (-1, 1))
    np.testing.assert_allclose(t[J["neck"]], (t[J["l_shoulder"]] + t[J["r_shoulder"]]) / 2)
    np.testing.assert_allclose(t[J["pelvis"]], (t[J["l_hip"]] + t[J["r_hip"]]) / 2)


@pytest.mark.parametrize("seed", range(5))
def test_complete_pose_recovers_a_similar_template(seed):
    rng = np.random.default_rng(seed)
    full = _similar(TEMPLATE_POSE, scale=rng.uniform(50, 500), angle=rng.uniform(-np.pi, np.pi),
                    shift=rng.uniform(-100, 600, 2))
    keep = rng.permutation(20)[:10]
    partial = np.full((20, 2), np.nan)
    partial[keep] = full[keep]
    out = complete_pose(partial)
    np.testing.assert_array_equal(out[keep], full[keep])  # given points kept exactly
    np.testing.assert_allclose(out, full, atol=1e-6)


def test_complete_pose_keeps_given_points_and_fills_plausibly():
    # a noisy person 135 px tall (3 px noise per point), 6 points given
    rng = np.random.default_rng(3)
    full = _similar(TEMPLATE_POSE, scale=135, angle=0.0, shift=(290, 80)) + rng.normal(0, 3, (20, 2))
    partial = np.full((20, 2), np.nan)
    given = [J[n] for n in ("head", "neck", "pelvis", "l_wrist", "r_ankle", "l_knee")]
    partial[given] = full[given]
    out = complete_pose(partial)
    np.testing.assert_array_equal(out[given], partial[given])
    assert np.isfinite(out).all()
    assert np.abs(out - full).max() < 15  # within ~0.1 body heights
    assert out[J["l_shoulder"], 0] > out[J["r_shoulder"], 0]


def test_complete_pose_two_points_and_mirror():
    pts = np.full((20, 2), np.nan)
    pts[J["pelvis"]], pts[J["neck"]] = (100, 200), (100, 140)
    out = complete_pose(pts)
    torso = 60.0
    scale = torso / (TEMPLATE_POSE[J["pelvis"], 1] - TEMPLATE_POSE[J["neck"], 1])
    np.testing.assert_allclose(out, (TEMPLATE_POSE - TEMPLATE_POSE[J["pelvis"]]) * scale + (100, 200), atol=1e-9)
    # a person seen from behind: their left on the image's left
    back = _similar(TEMPLATE_POSE * (-1, 1), angle=0.1)
    partial = np.full((20, 2), np.nan)
    keep = [J[n] for n in ("l_shoulder", "r_shoulder", "l_hip", "r_knee", "head")]
    partial[keep] = back[keep]
    np.testing.assert_allclose(complete_pose(partial), back, atol=1e-6)
    assert np.abs(complete_pose(partial, allow_mirror=False) - back).max() > 10


def test_complete_pose_needs_two_distinct_points():
    pts = np.full((20, 2), np.nan)
    pts[J["pelvis"]] = (100, 200)
    with pytest.raises(MotionPriorError, match=r"at least 2 given points.*got 1 \['pelvis'\]"):
        complete_pose(pts)
    pts[J["neck"]] = (100, 200)
    with pytest.raises(MotionPriorError, match="coincide"):
        complete_pose(pts)
    with pytest.raises(MotionPriorError, match="got 0"):
        complete_pose(np.full((20, 2), np.nan))


# --- from a detector ------------------------------------------------------------------------------

def _fake_kp(points, conf, w=320, h=240):
    return Keypoints2D(np.asarray(points, np.float32), np.asarray(conf, np.float32), w, h, 30.0, "fake.json")


def test_init_from_keypoints_filters():
    pts = np.tile(_similar(TEMPLATE_POSE, scale=150, angle=0, shift=(160, 40))[None], (2, 1, 1))
    conf = np.ones((2, 20))
    conf[1, J["l_hand"]] = 0.4
    pts[1, J["r_toe"]] = (400, 200)  # outside the 320 wide frame
    pts[0] = np.nan
    conf[0] = 0
    d = init_from_keypoints(_fake_kp(pts, conf), frame=1, min_confidence=0.5)
    assert d["frame"] == 1
    assert set(d["points"]) == set(JOINT_NAMES) - {"l_hand", "r_toe"}
    init = read_init(d, image_size=(240, 320))
    np.testing.assert_allclose(init.points[J["pelvis"]], pts[1, J["pelvis"]])
    with pytest.raises(MotionPriorError, match="nothing was detected"):
        init_from_keypoints(_fake_kp(pts, conf), frame=0)
    with pytest.raises(MotionPriorError, match="past the end; the file has 2 frames"):
        init_from_keypoints(_fake_kp(pts, conf), frame=2)
    with pytest.raises(MotionPriorError, match="min_confidence"):
        init_from_keypoints(_fake_kp(pts, conf), frame=1, min_confidence=2)


def test_real_init_from_mediapipe(jhmdb_clip):
    folder = jhmdb_clip
    kp = load_mediapipe_json(folder / "pseudo_labels" / f"{CLIP}.mediapipe_pose_full.json")
    init = read_init(init_from_keypoints(kp, 0), kp.image_size)
    assert init.given.sum() >= 15
    full = init.complete()
    assert np.isfinite(full).all()
    # she is at the image's right, about 135 px tall
    assert (full[:, 0] > 240).all()
    assert 60 < full[J["l_ankle"], 1] - full[J["head"], 1] < 140


# --- the picture ------------------------------------------------------------------------------------

def test_draw_init_writes_a_png(tmp_path):
    img = np.full((240, 320, 3), 40, np.uint8)
    pts = _similar(TEMPLATE_POSE, scale=180, angle=0, shift=(160, 30))
    given = np.zeros(20, bool)
    given[:8] = True
    poly = np.array([[100, 100], [140, 100], [140, 160], [100, 160]], float)
    path = draw_init(img, pts, tmp_path / "a" / "init.png", polygons=[poly], given=given)
    out = cv2.imread(str(path))[..., ::-1]
    assert out.shape == (480, 640, 3)  # doubled: the shorter side reaches 480 px
    assert not list((tmp_path / "a").glob(".*"))
    assert (np.abs(out.astype(int) - 40).sum(-1) > 60).sum() > 500  # something was drawn
    # given points green, filled ones orange, the polygon cyan (sampled in the enlarged picture)
    def at(p):
        u, v = np.round((np.asarray(p) + 0.5) * 2 - 0.5).astype(int)
        return out[v, u].astype(int)
    g = at(pts[J["pelvis"]])
    assert g[1] > 150 and g[0] < 120 and g[2] < 120
    f = at(pts[J["l_knee"]] + (2, 0))  # on the orange ring (radius 4 px of the doubled picture)
    assert f[0] > 150 and f[2] < 120
    c = at((100, 130))
    assert c[1] > 150 and c[2] > 150 and c[0] < 120
    # native size, grey image, NaN points skipped, torch-like polygons accepted
    pts[J["head"]] = np.nan
    draw_init(img[..., 0], pts, tmp_path / "b.png", scale=1, polygons=np.stack([poly, poly + 10]))
    assert cv2.imread(str(tmp_path / "b.png")).shape == (240, 320, 3)


def test_draw_init_errors(tmp_path):
    pts = np.zeros((20, 2))
    with pytest.raises(MotionPriorError, match=r"\(H, W, 3\) uint8"):
        draw_init(np.zeros((10, 10, 3), np.float32), pts, tmp_path / "x.png")
    with pytest.raises(MotionPriorError, match="polygon 0"):
        draw_init(np.zeros((10, 10, 3), np.uint8), pts, tmp_path / "x.png", polygons=[np.zeros((3, 3))])
    with pytest.raises(MotionPriorError, match="given"):
        draw_init(np.zeros((10, 10, 3), np.uint8), pts, tmp_path / "x.png", given=np.ones(3, bool))


# --- the command ------------------------------------------------------------------------------------

def test_parse_points():
    pts = parse_points(" pelvis=160,120  neck=160.5,-6e1;l_wrist=+1,.5 ")
    assert pts[J["pelvis"]].tolist() == [160, 120]
    assert pts[J["neck"]].tolist() == [160.5, -60]
    assert pts[J["l_wrist"]].tolist() == [1, 0.5]
    assert np.isnan(pts[J["head"]]).all()
    for text, message in [("pelvis=1", "expected name=u,v"), ("belly=1,2", "unknown point name 'belly'"),
                          ("neck=1,2 neck=3,4", "given twice"), ("  ", "no points given")]:
        with pytest.raises(MotionPriorError, match=message):
            parse_points(text)


def test_make_init_points_with_image(tmp_path, capsys):
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((240, 320, 3), 90, np.uint8))
    out = tmp_path / "init.json"
    rc = main(["--points", "pelvis=160,150 neck=160,90 l_wrist=190,140", "--out", str(out), "--frame", "4",
               "--image", str(image), "--png", str(tmp_path / "p.png")])
    assert rc == 0
    init = read_init(out, image_size=(240, 320))
    assert init.frame == 4 and init.given.sum() == 3
    assert cv2.imread(str(tmp_path / "p.png")).shape == (480, 640, 3)
    assert "wrote" in capsys.readouterr().out
    # --complete writes all 20
    assert main(["--points", "pelvis=160,150 neck=160,90", "--out", str(out), "--complete"]) == 0
    assert read_init(out).given.all()


def test_make_init_bad_input(tmp_path, capsys):
    out = tmp_path / "init.json"
    assert main(["--points", "pelvis=1,2 wrist=3,4", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown point name 'wrist'" in err and "valid names" in err
    assert not out.exists()
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.zeros((240, 320, 3), np.uint8))
    assert main(["--points", "pelvis=400,2", "--out", str(out), "--image", str(image)]) == 2
    assert "outside the 320 x 240" in capsys.readouterr().err
    assert main(["--from-mediapipe", str(tmp_path / "missing.json"), "--out", str(out)]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["--points", "pelvis=1,2", "--out", str(out), "--complete"]) == 2
    assert main(["--points", "pelvis=1,2", "--out", str(out), "--video", str(tmp_path / "none.mp4")]) == 2
    assert "none.mp4: no such file" in capsys.readouterr().err
    for argv in ([], ["--out", str(out)], ["--points", "pelvis=1,2"],
                 ["--points", "pelvis=1,2", "--from-mediapipe", "x.json", "--out", str(out)],
                 ["--points", "pelvis=1,2", "--out", str(out), "--png", "x.png"],
                 ["--points", "pelvis=1,2", "--out", str(out), "--frame", "zero"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2, argv
    assert not out.exists()


def test_make_init_from_a_coco_file_checks_the_points_against_the_image(tmp_path, capsys):
    import json

    from motionprior.io.keypoint_formats import COCO_KEYPOINTS

    kp = np.zeros((17, 3))
    kp[:, 2] = 0.9
    for i, n in enumerate(COCO_KEYPOINTS):  # a standing person, 100 px tall, about (160, 120)
        side = -1 if n.startswith("left") else 1
        y = {"nose": 70, "eye": 68, "ear": 70, "shoulder": 85, "elbow": 105, "wrist": 120, "hip": 125,
             "knee": 148, "ankle": 170}[n.split("_")[-1]]
        kp[i, :2] = (160 + side * (0 if n == "nose" else 12), y)
    coco = tmp_path / "coco.json"
    coco.write_text(json.dumps([{"image_id": 7, "keypoints": kp.reshape(-1).tolist(), "score": 0.9}]))
    out = tmp_path / "init.json"
    assert main(["--from-keypoints", str(coco), "--out", str(out)]) == 0    # a COCO file states no frame size
    init = read_init(out, image_size=(240, 320))
    assert init.given.sum() == 16 and not init.given[[7, 11, 15, 19]].any()  # no hands or toes in COCO
    np.testing.assert_allclose(init.points[0], [160.0, 125.0])             # the pelvis between the hips
    image = tmp_path / "small.png"
    cv2.imwrite(str(image), np.zeros((100, 150, 3), np.uint8))
    assert main(["--from-keypoints", str(coco), "--out", str(out), "--image", str(image)]) == 2
    assert "outside the 150 x 100" in capsys.readouterr().err


def test_make_init_help():
    proc = subprocess.run([sys.executable, "-m", "motionprior.tracker.make_init", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "--from-mediapipe" in proc.stdout and "l_wrist" in proc.stdout


def test_real_make_init_from_mediapipe_with_video(jhmdb_clip, tmp_path):
    folder = jhmdb_clip
    out = tmp_path / "init.json"
    png = tmp_path / "init.png"
    proc = subprocess.run(
        [sys.executable, "-m", "motionprior.tracker.make_init",
         "--from-mediapipe", str(folder / "pseudo_labels" / f"{CLIP}.mediapipe_pose_full.json"),
         "--frame", "5", "--out", str(out), "--video", str(folder / f"{CLIP}.avi"), "--png", str(png)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    init = read_init(out, image_size=(240, 320))
    assert init.frame == 5 and init.given.sum() >= 12
    pic = cv2.imread(str(png))
    assert pic.shape == (480, 640, 3)
    # the last frame is readable; a frame past the end and a wrong-sized image are refused
    assert main(["--from-mediapipe", str(folder / "pseudo_labels" / f"{CLIP}.mediapipe_pose_full.json"),
                 "--frame", "39", "--out", str(out), "--video", str(folder / f"{CLIP}.avi")]) == 0
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((100, 100, 3), np.uint8))
    assert main(["--from-mediapipe", str(folder / "pseudo_labels" / f"{CLIP}.mediapipe_pose_full.json"),
                 "--out", str(out), "--image", str(small)]) == 2
    assert main(["--points", "pelvis=1,2", "--frame", "40", "--out", str(out),
                 "--video", str(folder / f"{CLIP}.avi")]) == 2
