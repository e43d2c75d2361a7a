import math

import pytest
import torch

from motionprior.reconstruct.solver import _distinct_best


def _greedy(theta, score, keep, min_gap=0.35):
    """The selection one window at a time, as a reference."""
    out = []
    for n in range(score.shape[0]):
        picked = []
        for h in score[n].argsort(descending=True).tolist():
            if all(abs(math.remainder(float(theta[n, h] - theta[n, k]), 2 * math.pi)) > min_gap for k in picked):
                picked.append(h)
            if len(picked) == keep:
                break
        out.append(picked + picked[:1] * (keep - len(picked)))
    return torch.tensor(out)


def test_distinct_best_matches_the_greedy_choice_per_window():
    g = torch.Generator().manual_seed(0)
    theta = torch.rand(200, 8, generator=g, dtype=torch.float64) * 2 * math.pi
    theta[:20] = theta[:20, :1] + 0.1 * torch.rand(20, 8, generator=g, dtype=torch.float64)  # few distinct yaws
    theta[20:40, 1] = theta[20:40, 0] + 2 * math.pi - 0.2   # close across the wrap-around
    score = torch.randn(200, 8, generator=g, dtype=torch.float64)
    for keep in (1, 3, 5, 8):
        assert torch.equal(_distinct_best(theta, score, keep), _greedy(theta, score, keep))
    assert (_distinct_best(theta, score, 5)[:20] == score[:20].argmax(1, keepdim=True)).all()


def test_window_parts_cover_the_windows_in_order():
    from motionprior.reconstruct.parallel import MIN_WINDOWS_PER_WORKER, window_parts

    for n, workers in ((59, 2), (60, 3), (17, 2), (100, 7)):
        parts = window_parts(n, workers)
        assert parts[0].start == 0 and parts[-1].stop == n
        assert all(a.stop == b.start for a, b in zip(parts, parts[1:]))
        sizes = [p.stop - p.start for p in parts]
        assert len(parts) == min(workers, n // MIN_WINDOWS_PER_WORKER) and max(sizes) - min(sizes) <= 1
    assert window_parts(MIN_WINDOWS_PER_WORKER * 2 - 1, 2) == [slice(0, MIN_WINDOWS_PER_WORKER * 2 - 1)]
    assert len(window_parts(64, 1)) == 1
    assert len(window_parts(64, 0)) == min(torch.get_num_threads(), 64 // MIN_WINDOWS_PER_WORKER)
    assert len(window_parts(64, 0, "meta")) == 1  # one stream of kernels off the CPU


def test_threads_give_the_serial_solution(synth):
    import numpy as np

    from motionprior import reconstruct
    from motionprior.camera import project
    from motionprior.errors import MotionPriorError
    from motionprior.reconstruct import ReconstructConfig
    from motionprior.synth import generate_motion

    prior = synth[0]
    joints = torch.as_tensor(generate_motion("walk", rng=np.random.default_rng(3), num_frames=96).joints,
                             dtype=torch.float64)
    y = project(joints, torch.tensor(2.0, dtype=torch.float64), torch.tensor(150.0, dtype=torch.float64),
                torch.tensor([320.0, 240.0], dtype=torch.float64))
    y[30:50, 4:9] = float("nan")  # one part with missing points, one without
    one, two = (reconstruct(y, prior, config=ReconstructConfig(workers=w)) for w in (1, 2))
    assert len(one.window_starts) >= 16  # two parts of at least MIN_WINDOWS_PER_WORKER
    torch.testing.assert_close(two.joints3d, one.joints3d, rtol=0, atol=1e-5)
    torch.testing.assert_close(two.theta, one.theta, rtol=0, atol=1e-9)
    assert torch.equal(two.component, one.component)
    assert abs(two.log_posterior - one.log_posterior) < 1e-6 * abs(one.log_posterior)
    with pytest.raises(MotionPriorError, match="workers"):
        ReconstructConfig(workers=-1)


def test_hypotheses_far_behind_after_the_camera_update_skip_the_final_e_step(synth, monkeypatch):
    import importlib

    import numpy as np

    from motionprior.camera import project
    from motionprior.errors import MotionPriorError
    from motionprior.reconstruct import ReconstructConfig
    from motionprior.reconstruct.api import cut_windows
    from motionprior.reconstruct.posterior import prior_tensors
    from motionprior.synth import generate_motion

    solver = importlib.import_module("motionprior.reconstruct.solver")
    prior = synth[0]
    joints = torch.as_tensor(generate_motion("walk", rng=np.random.default_rng(5), num_frames=40).joints,
                             dtype=torch.float64)
    pts = project(joints, torch.tensor(0.9, dtype=torch.float64), torch.tensor(150.0, dtype=torch.float64),
                  torch.tensor([320.0, 240.0], dtype=torch.float64))
    _, y, mask = cut_windows(pts, torch.isfinite(pts).all(-1), 11, 5)
    skips = []
    real = solver._exact

    def spy(*args, **kw):
        if kw.get("group", 1) > 1:  # the final E-step
            skips.append(kw.get("skip"))
        return real(*args, **kw)

    monkeypatch.setattr(solver, "_exact", spy)
    cfg = lambda gap: ReconstructConfig(exact_prune_gap=gap, workers=1)
    pt, mom, st = prior_tensors(prior, cfg(0.0).exact_dim)
    off = solver.solve_snippets(prior, pt, y, mask, cfg(0.0), mom=mom, st=st)
    assert skips[-1] is None
    # a gap of almost 0: only each window's best after the camera update gets the final E-step
    tight = solver.solve_snippets(prior, pt, y, mask, cfg(1e-6), mom=mom, st=st)
    N, H = y.shape[0], cfg(0.0).keep_hypotheses
    assert int(skips[-1].sum()) == N * (H - 1)
    # the others keep the camera update's solution (solved in full only if stitching keeps one)
    # and rank below the window's best; only copies of that best are not approximate
    best = tight.objective.argmax(1)
    ar = torch.arange(N)
    assert not tight.approximate[ar, best].any() and tight.approximate.any()
    assert ((tight.theta == tight.theta[ar, best][:, None]) | tight.approximate).all()
    assert torch.isfinite(tight.objective).all() and torch.isfinite(tight.snippet).all()
    assert not off.approximate.all(1).any()
    with pytest.raises(MotionPriorError, match="exact_prune_gap"):
        ReconstructConfig(exact_prune_gap=-1.0)
