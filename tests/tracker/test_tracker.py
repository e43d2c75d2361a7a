import json

import numpy as np
import pytest
import torch

from motionprior import MotionPriorError, PriorConfig, SnippetLayout, SnippetPrior, snippets_from_motions
from motionprior.synth import generate_dataset, generate_motion
from motionprior.synth.video import render_video
from motionprior.tracker.appearance import TemplateBank, sample_parts
from motionprior.tracker.body import (NUM_PARAMS, body_points, constants_from_points, fit_parameters,
                                      part_affines)
from motionprior.tracker.config import TrackerConfig
from motionprior.tracker.feedback import forecast, forecasts
from motionprior.tracker.init import TEMPLATE_POSE
from motionprior.tracker.support import support_maps
from motionprior.tracker.track import track


def _pose(seed=0):
    m = generate_motion("idle", num_frames=12, rng=np.random.default_rng(seed))
    return m


def _still_video(motion, frames=6, shift=(0.0, 0.0), **kw):
    """A video of the first pose held still, the later frames shifted by ``shift`` pixels."""
    still = motion.slice(0, 1)
    a = render_video(still, image_size=(200, 200), body_height_px=150, **kw)
    b = render_video(still, image_size=(200, 200), body_height_px=150,
                     offset=np.asarray(a.offset) + np.asarray(shift), **kw)
    return np.concatenate([a.frames] + [b.frames] * (frames - 1)), a.points2d[0], b.points2d[0]


def test_parameters_round_trip_points():
    pose = torch.as_tensor(TEMPLATE_POSE * 200 + 100, dtype=torch.float64)
    const = constants_from_points(pose)
    p = fit_parameters(pose, const)
    assert p.shape == (NUM_PARAMS,)
    q = body_points(p, const)
    err = (q - pose).norm(dim=-1)
    chest = 1
    assert torch.cat([err[:chest], err[chest + 1:]]).max() < 1e-9
    assert err[chest] < 0.05 * float((pose[2] - pose[0]).norm())


def test_gradients_flow_through_the_warps():
    # bilinear sampling is exact on an image linear in (u, v), so finite differences are smooth
    v, u = torch.meshgrid(torch.arange(60.0), torch.arange(60.0), indexing="ij")
    img = torch.stack([0.3 * u + 0.1 * v, -0.2 * u + 0.5 * v, 0.05 * u * 0 + 0.7 * v]).double()
    pose = torch.as_tensor(TEMPLATE_POSE * 30 + np.array([30.0, 12.0]), dtype=torch.float64)
    const = constants_from_points(pose)
    p0 = fit_parameters(pose, const)

    def f(p):
        return sample_parts(img, part_affines(p, const, (3, 4)), (3, 4))

    assert torch.autograd.gradcheck(f, (p0.clone().requires_grad_(),), eps=1e-6, atol=1e-6)
    assert f(p0).abs().sum() > 0


def test_support_maps_zero_the_weight_of_an_occluded_part():
    A = torch.tensor([[[2.0, 0.0, 10.0], [0.0, 2.0, 10.0]], [[1.0, 0.0, 12.0], [0.0, 1.0, 12.0]]])
    vis = support_maps(A, (6, 6), torch.tensor([0.0, 1.0]))       # part 0 nearer, covers part 1
    assert vis[1, 1:-1, 1:-1].max() < 0.05
    assert vis[0].min() > 0.99
    vis = support_maps(A, (6, 6), torch.tensor([1.0, 0.0]))       # part 1 nearer: part 0 partly covered
    assert vis[1].min() > 0.99
    assert vis[0].min() < 0.05 and vis[0].max() > 0.99


def test_tracker_stays_put_on_a_still_video():
    frames, p0, _ = _still_video(_pose(), frames=5)
    tr = track(frames, p0, fps=25.0)
    assert tr.points.shape == (5, 20, 2) and tr.confidence.shape == (5, 20)
    assert tr.fps == 25.0  # an array has no rate of its own: the caller's is kept
    err = np.linalg.norm(tr.points - p0, axis=-1)
    assert err.max() < 1.0, err.max()


def test_a_rendered_translation_is_recovered():
    shift = (4.0, -3.0)
    frames, p0, p1 = _still_video(_pose(1), frames=3, shift=shift)
    tr = track(frames, p0, motion_weight=0.0)
    moved = tr.points[-1] - p0
    assert np.allclose(np.median(moved, 0), shift, atol=0.5), np.median(moved, 0)
    assert np.linalg.norm(tr.points[-1] - p1, axis=-1).mean() < 1.0


def test_confidence_falls_when_the_person_is_gone():
    m = _pose(2)
    v = render_video(m.slice(0, 1), image_size=(200, 200), body_height_px=150)
    empty = v.background[None]
    frames = np.concatenate([v.frames] * 4 + [empty] * 3)
    tr = track(frames, v.points2d[0])
    assert tr.confidence[1:4].mean() > 0.5
    assert tr.confidence[-1].mean() < 0.5 * tr.confidence[1:4].mean()


def test_multi_frame_template_resists_a_glitch():
    good = [torch.ones(14, 3, 4, 8)]
    bad = [torch.zeros(14, 3, 4, 8)]
    vis = [torch.ones(14, 4, 8)]
    single, multi = TemplateBank(frames=1), TemplateBank(frames=5)
    for bank in (single, multi):
        for _ in range(4):
            bank.add(good, vis)
        bank.add(bad, vis)
    assert float(single.template(0).mean()) == 0.0
    assert float(multi.template(0).mean()) == pytest.approx(0.8)
    # a frame where the part was hidden does not count
    hidden = TemplateBank(frames=5)
    hidden.add(good, vis)
    hidden.add(bad, [torch.zeros(14, 4, 8)])
    assert float(hidden.template(0).mean()) == pytest.approx(1.0)


@pytest.fixture(scope="module")
def walk_prior():
    """A small prior of synthetic walks, fitted once for the forecast tests."""
    motions = generate_dataset(num_subjects=6, motions_per_subject=4, num_frames=90, kinds=["walk"], seed=3)
    x = snippets_from_motions(motions, 11, 2, mirror=True)
    prior = SnippetPrior(PriorConfig(num_components=4, rank=20, kmeans_restarts=1), SnippetLayout()).fit(x)
    return prior


def test_forecast_predicts_the_next_frame_of_a_walk(walk_prior):
    prior = walk_prior
    walk = generate_motion("walk", rng=np.random.default_rng(21), num_frames=20)
    v = render_video(walk, image_size=(240, 240), body_height_px=180, theta=0.5)
    t = 10
    fc = forecast(prior, v.points2d[:t], np.ones((t, 20)))
    err = np.linalg.norm(fc.points.numpy() - v.points2d[t], axis=-1)
    still = np.linalg.norm(v.points2d[t - 1] - v.points2d[t], axis=-1)
    assert err.mean() < 0.7 * still.mean() + 1.0, (err.mean(), still.mean())
    assert fc.part_depth.shape == (14,) and torch.isfinite(fc.sigma).all()


def test_forecasts_predict_several_frames_ahead_from_one_reconstruction(walk_prior):
    prior = walk_prior
    walk = generate_motion("walk", rng=np.random.default_rng(21), num_frames=20)
    v = render_video(walk, image_size=(240, 240), body_height_px=180, theta=0.5)
    t = 10
    one, two = forecasts(prior, v.points2d[:t], np.ones((t, 20)), 2)
    err = lambda fc, k: float(np.linalg.norm(fc.points.numpy() - v.points2d[k], axis=-1).mean())
    still = float(np.linalg.norm(v.points2d[t - 1] - v.points2d[t + 1], axis=-1).mean())
    assert err(two, t + 1) < 0.7 * still + 1.0, (err(two, t + 1), still)      # two frames ahead
    assert err(two, t + 1) < err(one, t + 1) and err(one, t) < err(one, t + 1)  # each is its own frame
    assert float(two.sigma.mean()) > float(one.sigma.mean())                  # further ahead: less sure
    assert forecasts(prior, v.points2d[:5], np.ones((5, 20)), 7) is None       # 4 slots left for 5 frames


def test_a_forecast_from_fewer_frames_is_less_sure_of_the_pelvis(walk_prior):
    """With fewer than 10 frames seen the predicted frame must not fall on the snippet's middle
    frame, whose pelvis the canonical frame pins: there its std left out where the body had
    moved to (sports2d: a pelvis 28-35 px off at a std of 0.9 px dragged the track away)."""
    prior = walk_prior
    for seed, theta in ((21, 0.5), (22, 1.5), (23, 1.57)):
        walk = generate_motion("walk", rng=np.random.default_rng(seed), num_frames=20)
        v = render_video(walk, image_size=(240, 480), body_height_px=180, theta=theta)
        few = forecast(prior, v.points2d[5:10], np.ones((5, 20)))
        many = forecast(prior, v.points2d[:10], np.ones((10, 20)))
        assert float(few.sigma[0]) >= float(many.sigma[0]), (seed, float(few.sigma[0]), float(many.sigma[0]))
        err = float(np.linalg.norm(few.points[0].numpy() - v.points2d[10, 0]))
        assert err < 3 * float(few.sigma[0]) + 1.0, (seed, err, float(few.sigma[0]))


def test_a_sixty_fps_forecast_reads_the_frames_at_their_times(walk_prior):
    """At 60 fps the last 20 frames cover the prior's 10; fed as if at 30 fps, the snippet
    would show the walk at half speed and the next frame would be predicted too far ahead."""
    prior = walk_prior
    walk = generate_motion("walk", rng=np.random.default_rng(21), num_frames=30)
    v = render_video(walk.resample(60.0), image_size=(240, 240), body_height_px=180, theta=0.5)
    t = 40
    at_rate = forecast(prior, v.points2d[:t], np.ones((t, 20)), fps=60.0)
    as_if_30 = forecast(prior, v.points2d[t - 10:t], np.ones((10, 20)))
    err = lambda fc: float(np.linalg.norm(fc.points.numpy() - v.points2d[t], axis=-1).mean())
    assert err(at_rate) < 0.85 * err(as_if_30), (err(at_rate), err(as_if_30))
    assert forecast(prior, v.points2d[:8], np.ones((8, 20)), fps=60.0) is None  # 4 frames' time: too little


def test_bad_input_gets_clear_errors(tmp_path):
    frames, p0, _ = _still_video(_pose(), frames=2)
    with pytest.raises(MotionPriorError, match="no such file"):
        track(tmp_path / "missing.mp4", p0)
    with pytest.raises(MotionPriorError, match="outside|inside"):
        track(frames[:, :100, :100], p0)                      # init for a larger frame
    bad = tmp_path / "init.json"
    bad.write_text('{"frame": 0, "points": {"pelvis": [NaN, 3.0], "neck": [10, 10]}}')
    with pytest.raises(MotionPriorError, match="pelvis"):
        track(frames, bad)
    late = tmp_path / "late.json"
    late.write_text(json.dumps({"frame": 9, "points": {"pelvis": p0[0].tolist(), "neck": p0[2].tolist()}}))
    with pytest.raises(MotionPriorError, match="frame 9"):
        track(frames, late)
    with pytest.raises(MotionPriorError, match="uint8"):
        track(frames.astype(np.float32), p0)
    with pytest.raises(MotionPriorError, match="unknown tracker options"):
        track(frames, p0, levels_=2)
    with pytest.raises(MotionPriorError, match="levels"):
        TrackerConfig(levels=0)


def test_sample_parts_equals_kornia_warp_affine():
    from motionprior.tracker.appearance import sample_parts_kornia

    g = torch.Generator().manual_seed(0)
    img = torch.rand(3, 60, 80, generator=g, dtype=torch.float64)
    A = torch.tensor([[[1.3, 0.4, 10.0], [-0.3, 0.9, 20.0]], [[1.0, 0.0, 70.0], [0.0, 1.0, 50.0]]], dtype=torch.float64)
    ours, ref = sample_parts(img, A, (10, 20)), sample_parts_kornia(img, A, (10, 20))
    assert ours.shape == (2, 3, 10, 20)
    assert torch.allclose(ours, ref, atol=1e-9)
    assert (ours[1] == 0).any()        # part of the second patch leaves the image: zero padding


def test_the_pyramid_has_the_configured_levels():
    from motionprior.tracker.pyramid import image_pyramid

    frame = np.zeros((64, 96, 3), np.uint8)
    assert [tuple(p.shape[-2:]) for p in image_pyramid(frame, 3)] == [(64, 96), (32, 48), (16, 24)]
    assert len(image_pyramid(frame, 1)) == 1


def test_the_pyramid_equals_kornias():
    from kornia.geometry.transform import build_pyramid

    from motionprior.tracker.pyramid import image_pyramid

    rng = np.random.default_rng(3)
    for h, w in ((64, 96), (61, 87)):                  # odd sizes: kornia's floor and bilinear resize
        frame = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
        ref = build_pyramid(torch.from_numpy(frame).permute(2, 0, 1)[None].float() / 255.0, 3)
        ours = image_pyramid(frame, 3)
        for a, b in zip(ours, ref):
            assert a.shape == b.shape[1:] and a.is_contiguous()
            assert (a - b[0]).abs().max() < 1e-6


def test_pyramid_levels_keep_the_body_resolvable():
    from motionprior.tracker.track import pyramid_levels

    cfg = TrackerConfig(levels=3, min_body_px=60.0)
    assert [pyramid_levels(h, cfg) for h in (50.0, 130.0, 300.0, 2000.0)] == [1, 2, 3, 3]
    assert pyramid_levels(300.0, TrackerConfig(levels=3, min_body_px=0.0)) == 3
