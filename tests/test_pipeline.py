"""reconstruct_video, the output folder, the CLI and the demo, end to end on small synthetic cases."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

import motionprior as mp
from motionprior.cli import main as cli
from motionprior.synth import generate_dataset, generate_motion
from motionprior.synth.video import render_video, write_video
from motionprior.tracker.init import write_init


@pytest.fixture(scope="module")
def prior():
    motions = generate_dataset(num_subjects=6, motions_per_subject=4, num_frames=90, kinds=["walk", "idle"], seed=4)
    x = mp.snippets_from_motions(motions, 11, 2, mirror=True)
    return mp.SnippetPrior(mp.PriorConfig(num_components=4, rank=20, kmeans_restarts=1)).fit(x)


@pytest.fixture(scope="module")
def clip():
    m = generate_motion("walk", num_frames=16, rng=np.random.default_rng(8))
    return m, render_video(m, theta=0.8, image_size=(160, 200), body_height_px=120, seed=2)


def test_reconstruct_video_tracks_and_lifts(prior, clip):
    m, vid = clip
    res = mp.reconstruct_video(vid.frames, vid.points2d[0], prior)
    T = vid.num_frames
    assert res.joints3d.shape == (T, 20, 3) and res.joint_std.shape == (T, 20)
    assert res.track.points.shape == (T, 20, 2)
    assert np.linalg.norm(res.track.points - vid.points2d, axis=-1).mean() < 5.0
    truth = mp.camera.to_camera(torch.as_tensor(m.joints).double(), torch.tensor(0.8).double())
    err = 1000 * float(mp.metrics.p_mpjpe(torch.as_tensor(res.joints3d).double(), truth))
    flat = truth.clone()
    flat[..., 2] = 0
    assert err < 0.8 * 1000 * float(mp.metrics.p_mpjpe(flat, truth))
    d = res.diagnostics
    assert d.reprojection_px.shape == (T,) and np.nanmean(d.reprojection_px) < 10.0


def test_outputs_are_written_and_the_bvh_round_trips(prior, clip, tmp_path):
    from motionprior.outputs import write_outputs

    _, vid = clip
    res = mp.reconstruct_video(vid.frames, vid.points2d[0], prior)
    paths = write_outputs(tmp_path, res, vid.frames, fps=30.0)
    for name in ("track_npz", "track_json", "motion_npz", "motion_json", "bvh", "overlay", "turntable", "summary",
                 "floor_plan", "preview"):
        assert paths[name].stat().st_size > 0, name
    z = np.load(paths["motion_npz"])
    back = mp.load_motion(paths["bvh"])
    assert back.num_frames == vid.num_frames
    err = np.abs(back.joints - z["joints_world"]).max()
    assert err < 1e-3, err
    # the world joints are the camera-frame ones moved by the fitted camera's rotation and position
    R, t = z["camera_rotation"], z["camera_translation"]
    np.testing.assert_allclose((z["joints3d"] - t) @ R, z["joints_world"], atol=1e-5)
    # the rigid joints stay close to the reconstruction itself
    assert np.linalg.norm(z["joints3d"] - z["joints3d_raw"], axis=-1).mean() < 0.03
    doc = json.loads(paths["motion_json"].read_text())
    assert len(doc["frames"]) == vid.num_frames
    assert not list(tmp_path.glob(".*"))


def test_cli_reconstruct_end_to_end_and_bad_input(prior, clip, tmp_path, capsys):
    _, vid = clip
    video = write_video(tmp_path / "clip.mp4", vid.frames, 24.0)
    init = write_init(tmp_path / "init.json", vid.points2d[0])
    ckpt = prior.save(tmp_path / "prior.pt")
    out = tmp_path / "out"
    tb = tmp_path / "tb"
    assert cli(["reconstruct", str(video), "--init", str(init), "--prior", str(ckpt), "--out", str(out), "--quiet",
                "--tensorboard", str(tb)]) == 0
    assert (out / "motion.bvh").exists() and (out / "turntable.mp4").exists()
    # the video's own frame rate, in the track as in the 3D motion
    assert float(np.load(out / "track.npz")["fps"]) == float(np.load(out / "motion3d.npz")["fps"]) == 24.0
    assert any(p.name.startswith("events.out.tfevents") for p in tb.iterdir())
    # bad input: a clear message naming the file, status 2, nothing written
    cases = {
        "missing video": ([str(tmp_path / "nope.mp4"), "--init", str(init)], "nope.mp4"),
        "unreadable video": ([str(init), "--init", str(init)], "init.json"),
        "missing prior": ([str(video), "--init", str(init), "--prior", str(tmp_path / "p.pt")], "p.pt"),
    }
    (tmp_path / "big.json").write_text(json.dumps({"frame": 0, "points": {"pelvis": [900.0, 50.0], "neck": [10, 10]}}))
    cases["init for another frame size"] = ([str(video), "--init", str(tmp_path / "big.json")], "pelvis")
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    cases["bad prior"] = ([str(video), "--init", str(init), "--prior", str(tmp_path / "bad.pt")], "bad.pt")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    cases["unwritable out"] = ([str(video), "--init", str(init), "--out", str(blocker / "sub")], "cannot be written")
    for name, (args, needle) in cases.items():
        argv = ["reconstruct", *args]
        if "--prior" not in argv:
            argv += ["--prior", str(ckpt)]
        if "--out" not in argv:
            argv += ["--out", str(tmp_path / f"o_{name.replace(' ', '_')}")]
        capsys.readouterr()
        assert cli(argv + ["--quiet"]) == 2, name
        err = capsys.readouterr().err
        assert "error:" in err and needle in err, (name, err)
        assert not Path(argv[argv.index("--out") + 1]).exists(), name  # not even an empty folder


def test_reconstruct_video_passes_detections_to_the_tracker(prior, clip):
    _, vid = clip
    bad = vid.points2d.copy()
    bad[4:] += 25.0                   # detections that disagree with the video from frame 4 on
    guided = mp.reconstruct_video(vid.frames, vid.points2d[0], prior, detections=bad)
    plain = mp.reconstruct_video(vid.frames, vid.points2d[0], prior)
    moved = np.linalg.norm(guided.track.points[-1] - plain.track.points[-1], axis=-1).mean()
    assert moved > 5.0, moved          # the tracker heard them
    assert guided.joints3d.shape == plain.joints3d.shape


def test_cli_track_favours_detections(clip, tmp_path, capsys):
    _, vid = clip
    video = write_video(tmp_path / "clip.mp4", vid.frames, 24.0)
    init = write_init(tmp_path / "init.json", vid.points2d[0])
    det = mp.Track(points=vid.points2d.astype(np.float32), confidence=np.ones(vid.points2d.shape[:2], np.float32),
                   params=np.zeros((vid.num_frames, 34)), part_visibility=np.ones((vid.num_frames, 14)),
                   part_residual=np.zeros((vid.num_frames, 14)), part_depth=np.zeros((vid.num_frames, 14)),
                   frames=np.arange(vid.num_frames), image_size=vid.frames.shape[1:3], fps=24.0, constants=None,
                   config=mp.TrackerConfig()).save(tmp_path / "det.json")  # true points in the track.json format
    assert cli(["track", str(video), "--init", str(init), "--out", str(tmp_path / "a"), "--quiet", "--max-frames", "10",
                "--detections", str(det)]) == 0
    pts = np.load(tmp_path / "a" / "track.npz")["points"]
    assert pts.shape == (10, 20, 2) and np.linalg.norm(pts - vid.points2d[:10], axis=-1).mean() < 2.0
    capsys.readouterr()
    assert cli(["track", str(video), "--init", str(init), "--out", str(tmp_path / "b"), "--quiet",
                "--detections", str(tmp_path / "none.json")]) == 2
    assert "none.json" in capsys.readouterr().err


def test_cli_help_for_every_command(capsys):
    for cmd in ("reconstruct", "lift", "demo", "track", "detect", "make-init"):
        with pytest.raises(SystemExit) as e:
            cli([cmd, "--help"])
        assert e.value.code == 0
        assert "usage" in capsys.readouterr().out.lower()
    with pytest.raises(SystemExit) as e:   # Hydra's help for train/fit_prior.py
        cli(["fit-prior", "--help"])
    assert e.value.code in (0, None)
    assert "fit_prior" in capsys.readouterr().out


def test_demo_runs_and_writes_every_output(tmp_path):
    from motionprior.demo import run_demo

    r = run_demo(tmp_path / "demo", frames=14, components=4, progress=False)
    for name in ("prior", "video", "init", "bvh", "overlay", "turntable", "summary", "motion_npz", "track_json"):
        assert r.outputs[name].stat().st_size > 0, name
    assert r.error2d_px < 5.0
    assert 0 < r.p_mpjpe_mm < 150


def test_track_sigma_scales_with_the_body_in_pixels():
    from motionprior.pipeline import track_sigma

    pose = np.zeros((5, 20, 2))
    pose[..., 1] = np.linspace(0, 600, 20)          # a 600 px tall body
    assert track_sigma(pose) == pytest.approx(6.0)
    assert track_sigma(pose / 10) == 2.0             # never below the floor
    pose[0] = np.nan
    assert track_sigma(pose) == pytest.approx(6.0)


def _coco_results(points2d: np.ndarray, score: float = 0.9) -> list[dict]:
    """A COCO-17 results list made from body points ``(T, 20, 2)``: both ears at the head point."""
    from motionprior.io.keypoint_formats import COCO_KEYPOINTS

    J = {n: i for i, n in enumerate(mp.JOINT_NAMES)}
    src = [J["head"] if n in ("nose", "left_eye", "right_eye", "left_ear", "right_ear")
           else J[{"left": "l", "right": "r"}[n.split("_")[0]] + "_" + n.split("_", 1)[1]] for n in COCO_KEYPOINTS]
    rows = []
    for t, p in enumerate(points2d):
        kp = np.concatenate([p[src], np.full((17, 1), score)], 1)
        rows.append({"image_id": t, "category_id": 1, "keypoints": kp.reshape(-1).tolist(), "score": score})
    return rows


def test_lift_keypoints_reads_coco_and_drops_unsure_points(prior, clip, tmp_path):
    m, vid = clip
    rows = _coco_results(vid.points2d)
    path = tmp_path / "coco.json"
    path.write_text(json.dumps(rows))
    out = mp.lift_keypoints(path, prior, fps=24.0, solver={"sigma": 2.0})
    res = out.reconstruction
    assert out.fps == 24.0 and res.joints3d.shape == (vid.num_frames, 20, 3)
    truth = mp.camera.to_camera(torch.as_tensor(m.joints).double(), torch.tensor(0.8).double())
    err = 1000 * float(mp.metrics.p_mpjpe(res.joints3d.double(), truth))
    flat = truth.clone()
    flat[..., 2] = 0
    assert err < 0.8 * 1000 * float(mp.metrics.p_mpjpe(flat, truth)), err
    assert np.nanmedian(out.diagnostics.reprojection_px) < 5.0
    # garbage at a confidence under min_confidence changes nothing
    knee = 13  # COCO's left_knee
    for r in rows[3:7]:
        r["keypoints"][3 * knee: 3 * knee + 3] = [5000.0, -900.0, 0.1]
    path.write_text(json.dumps(rows))
    bad = mp.lift_keypoints(path, prior, fps=24.0, solver={"sigma": 2.0})
    for r in rows[3:7]:  # the same file with the knee missing there
        r["keypoints"][3 * knee: 3 * knee + 3] = [0.0, 0.0, 0.0]
    path.write_text(json.dumps(rows))
    missing = mp.lift_keypoints(path, prior, fps=24.0, solver={"sigma": 2.0})
    assert torch.allclose(bad.reconstruction.joints3d, missing.reconstruction.joints3d)
    with pytest.raises(mp.MotionPriorError, match="min_confidence must be in"):
        mp.lift_keypoints(path, prior, min_confidence=2)
    with pytest.raises(mp.MotionPriorError, match="no point has a confidence of 0.95 or more"):
        mp.lift_keypoints(path, prior, min_confidence=0.95)
    # frames before the person appears are left out, not made up
    late = _coco_results(vid.points2d)
    for r in late:
        r["image_id"] += 3
    path.write_text(json.dumps(late))
    kp = mp.load_keypoints(path, fps=24.0, first_image_id=0)
    shifted = mp.lift_keypoints(kp, prior, solver={"sigma": 2.0})
    assert kp.num_frames == vid.num_frames + 3
    assert shifted.frames.tolist() == list(range(3, vid.num_frames + 3))
    assert torch.allclose(shifted.reconstruction.joints3d, res.joints3d)


def test_cli_lift_writes_the_motion_and_refuses_bad_input(prior, clip, tmp_path, capsys):
    _, vid = clip
    coco = tmp_path / "coco.json"
    coco.write_text(json.dumps(_coco_results(vid.points2d)))
    ckpt = prior.save(tmp_path / "prior.pt")
    out = tmp_path / "lift"
    assert cli(["lift", str(coco), "--prior", str(ckpt), "--out", str(out), "--fps", "24", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert f"lifted frames 0-{vid.num_frames - 1} of {vid.num_frames}" in printed and "at 24 frames/s" in printed
    z = np.load(out / "motion3d.npz")
    assert z["joints3d"].shape == (vid.num_frames, 20, 3) and z["inlier"].shape == (vid.num_frames,)
    back = mp.load_motion(out / "motion.bvh", fps="native")
    assert back.num_frames == vid.num_frames and back.fps == pytest.approx(24.0)
    assert (out / "summary.png").stat().st_size > 0 and not list(out.glob(".*"))
    assert not (out / "overlay.mp4").exists()
    # with the video: its rate for a file that states none, and the overlay and turntable videos
    video = write_video(tmp_path / "clip.mp4", vid.frames, 24.0)
    seen = tmp_path / "seen"
    assert cli(["lift", str(coco), "--prior", str(ckpt), "--out", str(seen), "--video", str(video), "--quiet"]) == 0
    assert "at 24 frames/s" in capsys.readouterr().out
    from motionprior.io.video import read_video

    over, _ = read_video(seen / "overlay.mp4")
    turn, _ = read_video(seen / "turntable.mp4")
    assert over.shape == vid.frames.shape and turn.shape[:3] == (vid.num_frames, 160, 200 + 160)
    assert (seen / "preview.jpg").stat().st_size > 0
    short = write_video(tmp_path / "short.mp4", vid.frames[:5], 24.0)
    assert cli(["lift", str(coco), "--prior", str(ckpt), "--out", str(seen), "--video", str(short), "--quiet"]) == 2
    assert f"has 5 frames, but the keypoints have {vid.num_frames}" in capsys.readouterr().err
    # two people: --all-people lifts each to its own folder
    two = _coco_results(vid.points2d)
    for r in _coco_results(vid.points2d + np.array([0.0, 400.0]), score=0.5):
        two.append(r)
    both = tmp_path / "two.json"
    both.write_text(json.dumps(two))
    each = tmp_path / "each"
    assert cli(["lift", str(both), "--prior", str(ckpt), "--out", str(each), "--fps", "24", "--all-people", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "person 0: lifted" in printed and "person 1: lifted" in printed
    z0, z1 = np.load(each / "person_0" / "motion3d.npz"), np.load(each / "person_1" / "motion3d.npz")
    assert z0["joints3d"].shape == z1["joints3d"].shape == (vid.num_frames, 20, 3)
    assert cli(["lift", str(both), "--prior", str(ckpt), "--out", str(each), "--all-people", "--box", "0,0,9,9",
                "--quiet"]) == 2
    assert "give one of them" in capsys.readouterr().err
    assert cli(["lift", str(tmp_path / "none.json"), "--prior", str(ckpt), "--out", str(out), "--quiet"]) == 2
    assert "none.json: no such file" in capsys.readouterr().err
    track_file = tmp_path / "pts.json"
    from motionprior.io.keypoints2d import points_json

    track_file.write_text(json.dumps(points_json(vid.points2d, np.ones((vid.num_frames, 20)), range(vid.num_frames),
                                                 (160, 200), 30.0)))
    assert cli(["lift", str(track_file), "--prior", str(ckpt), "--out", str(out), "--fps", "24", "--quiet"]) == 2
    assert "says 30 frames/s, but fps says 24" in capsys.readouterr().err


def test_cli_lift_reads_a_videopose3d_dataset_file(prior, clip, tmp_path, capsys):
    _, vid = clip
    rows = _coco_results(vid.points2d, score=1.0)
    coco = np.array([r["keypoints"] for r in rows]).reshape(len(rows), 17, 3)[..., :2].astype(np.float32)
    npz = tmp_path / "data_2d_custom_mine.npz"
    np.savez_compressed(npz, positions_2d={"a.mp4": {"custom": [coco]}, "b.mp4": {"custom": [coco[:12]]}},
                        metadata={"layout_name": "coco", "video_metadata": {"a.mp4": {"w": 200, "h": 160},
                                                                            "b.mp4": {"w": 200, "h": 160}}})
    ckpt = prior.save(tmp_path / "prior.pt")
    assert cli(["lift", str(npz), "--prior", str(ckpt), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "name one with entry= (motionprior lift --entry)" in capsys.readouterr().err
    assert cli(["lift", str(npz), "--prior", str(ckpt), "--out", str(tmp_path / "p"), "--entry", "a.mp4", "--fps", "24",
                "--quiet"]) == 0
    # the file states the frame size: a pinhole camera by default, with absolute depth
    pinhole = json.loads((tmp_path / "p" / "motion3d.json").read_text())["camera"]
    assert pinhole["model"] == "pinhole" and pinhole["image_size"] == [200, 160]
    assert np.load(tmp_path / "p" / "motion3d.npz")["joints3d_raw"][..., 2].min() > 0
    # COCO results do not: the same lift needs the same (orthographic) camera for both
    assert cli(["lift", str(npz), "--prior", str(ckpt), "--out", str(tmp_path / "o"), "--entry", "a.mp4", "--fps", "24",
                "--camera", "orthographic", "--quiet"]) == 0
    json_file = tmp_path / "coco.json"
    json_file.write_text(json.dumps(rows))
    assert cli(["lift", str(json_file), "--prior", str(ckpt), "--out", str(tmp_path / "c"), "--fps", "24", "--quiet"]) == 0
    a, c = np.load(tmp_path / "o" / "motion3d.npz"), np.load(tmp_path / "c" / "motion3d.npz")
    assert a["joints3d"].shape == (vid.num_frames, 20, 3)
    np.testing.assert_allclose(a["joints3d"], c["joints3d"], atol=1e-4)   # the same points, the same lift
    np.save(tmp_path / "coco.npy", coco)                                    # a bare array names its layout
    assert cli(["lift", str(tmp_path / "coco.npy"), "--prior", str(ckpt), "--out", str(tmp_path / "n"), "--quiet"]) == 2
    assert "layout='coco' or layout='h36m' (motionprior lift --layout)" in capsys.readouterr().err
    assert cli(["lift", str(tmp_path / "coco.npy"), "--prior", str(ckpt), "--out", str(tmp_path / "n"), "--layout", "coco",
                "--fps", "24", "--quiet"]) == 0
    np.testing.assert_allclose(np.load(tmp_path / "n" / "motion3d.npz")["joints3d"], c["joints3d"], atol=1e-4)


def test_cli_detect_with_a_prior_lifts_as_lift_does(prior, clip, tmp_path, monkeypatch, capsys):
    """``detect --prior`` (its detector replaced by the clip's true points) writes what ``lift``
    writes for its detections.json and the video."""
    import motionprior.detect as det
    from motionprior.io.keypoints2d import Keypoints2D

    _, vid = clip
    T = vid.num_frames
    conf = np.where(np.arange(20) % 7 == 3, 0.1, 0.9) * np.ones((T, 1))   # a few unsure points
    found = Keypoints2D(vid.points2d.astype(np.float32), conf.astype(np.float32), 200, 160, 24.0, "stub")
    monkeypatch.setattr(det, "detect_video", lambda frames, **kw: found)
    video = write_video(tmp_path / "clip.mp4", vid.frames, 24.0)
    ckpt = prior.save(tmp_path / "prior.pt")
    assert cli(["detect", str(video), "--out", str(tmp_path / "d"), "--prior", str(ckpt), "--quiet"]) == 0
    assert f"lifted frames 0-{T - 1} of {T}" in capsys.readouterr().out
    for name in ("detections.json", "init.json", "motion3d.npz", "motion3d.json", "motion.bvh", "summary.png",
                 "overlay.mp4", "turntable.mp4", "preview.jpg"):
        assert (tmp_path / "d" / name).stat().st_size > 0, name
    assert cli(["lift", str(tmp_path / "d" / "detections.json"), "--prior", str(ckpt), "--out", str(tmp_path / "l"),
                "--quiet"]) == 0
    a, b = np.load(tmp_path / "d" / "motion3d.npz"), np.load(tmp_path / "l" / "motion3d.npz")
    np.testing.assert_allclose(a["joints3d"], b["joints3d"], atol=1e-4)
    assert cli(["detect", str(video), "--out", str(tmp_path / "e"), "--prior", str(tmp_path / "none.pt"),
                "--quiet"]) == 2
    assert "none.pt" in capsys.readouterr().err and not (tmp_path / "e" / "detections.json").exists()
