"""reconstruct(): the closed-form posterior, robustness, stitching, and input checks."""

import copy
import math

import numpy as np
import pytest
import torch

from motionprior import MotionPriorError, PriorConfig, SnippetLayout, SnippetPrior
from motionprior.camera import project, to_camera
from motionprior.metrics import p_mpjpe
from motionprior.reconstruct import ReconstructConfig, reconstruct
from motionprior.reconstruct.exact import SubspaceTensors, exact_posteriors, subspace_snippets
from motionprior.reconstruct.posterior import PriorTensors
from motionprior.reconstruct.stitch import blend
from motionprior.synth import generate_motion

F64 = torch.float64


def _render(joints, theta=0.7, scale=150.0):
    X = torch.as_tensor(joints, dtype=F64)
    th = torch.tensor(theta, dtype=F64)
    y = project(X, th, torch.tensor(scale, dtype=F64), torch.tensor([320.0, 240.0], dtype=F64))
    return y, to_camera(X, th)


def test_training_snippet_with_true_camera_has_near_zero_error(synth):
    _, x, _ = synth
    # a prior whose clusters are spanned by their members (rank >= cluster size - 1), so any
    # training snippet lies in its component's subspace
    few = x[::40][:40].double()
    cfg = PriorConfig(num_components=2, rank=40, kmeans_restarts=1, points_per_direction=0)
    prior = SnippetPrior(cfg, SnippetLayout()).fit(few)
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, dim=prior.dim)
    theta, s, v = torch.tensor([0.4], dtype=F64), torch.tensor([150.0], dtype=F64), torch.tensor([[300.0, 200.0]], dtype=F64)
    for i in (0, 17, 33):
        X = few[i].reshape(1, 220, 3)
        j = int(prior.predict(few[i : i + 1]))
        y = project(X, theta, s, v)
        w = torch.ones(1, 220, dtype=F64)
        post = exact_posteriors(pt, st, torch.tensor([[j]]), y, w, theta, s, v, sigma=0.1)
        err = (subspace_snippets(pt, st, torch.tensor(j), post.coeff[0, 0]) - X[0]).norm(dim=-1).mean()
        assert float(err) < 0.005, float(err)  # metres: depth restored too


def test_closed_form_posterior_equals_brute_force(synth):
    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, dim=80)
    X = x[5:6].double().reshape(1, 220, 3)
    theta, s, v = torch.tensor([1.0], dtype=F64), torch.tensor([120.0], dtype=F64), torch.tensor([[10.0, 5.0]], dtype=F64)
    y = project(X, theta, s, v) + 0.5 * torch.randn(1, 220, 2, generator=torch.Generator().manual_seed(0), dtype=F64)
    w = torch.rand(1, 220, generator=torch.Generator().manual_seed(1), dtype=F64)
    w[0, :20] = 0.0
    j = 2
    post = exact_posteriors(pt, st, torch.tensor([[j]]), y, w, theta, s, v, sigma=1.5)
    # brute force: minimise the same negative log-posterior over the subspace coordinates
    E, mu, Pi = st.E, pt.means[j], st.precision[j]
    c = torch.zeros(E.shape[-1], dtype=F64, requires_grad=True)
    opt = torch.optim.LBFGS([c], max_iter=1000, tolerance_grad=1e-12, tolerance_change=1e-15,
                            line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        pred = project((mu + E @ c)[None], theta, s, v)[0]
        loss = 0.5 * (w[0] * ((y[0] - pred) ** 2).sum(-1)).sum() / 1.5 ** 2 + 0.5 * c @ Pi @ c
        loss.backward()
        return loss

    opt.step(closure)
    torch.testing.assert_close(post.coeff[0, 0], c.detach(), atol=1e-6, rtol=1e-5)


def test_gradients_of_the_posterior_are_finite(synth):
    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, dim=80)
    X = x[:2].double().reshape(2, 220, 3)
    theta = torch.tensor([0.3, 2.0], dtype=F64, requires_grad=True)
    s = torch.tensor([100.0, 150.0], dtype=F64, requires_grad=True)
    v = torch.zeros(2, 2, dtype=F64, requires_grad=True)
    y = project(X, theta.detach(), s.detach(), v.detach())
    post = exact_posteriors(pt, st, torch.arange(8).expand(2, 8), y, torch.ones(2, 220, dtype=F64), theta, s, v, 2.0)
    post.log_evidence.sum().backward()
    for t in (theta, s, v):
        assert torch.isfinite(t.grad).all() and t.grad.abs().sum() > 0


@pytest.fixture(scope="module")
def walk(synth):
    m = generate_motion("walk", rng=np.random.default_rng(11), num_frames=40)
    return _render(m.joints)


def test_reconstruct_beats_flat_without_flips(synth, walk):
    prior, _, _ = synth
    y, true_cam = walk
    res = reconstruct(y, prior, ground_contact=False)
    assert res.joints3d.shape == (40, 20, 3) and res.joint_std.shape == (40, 20)
    flat = torch.cat([true_cam[..., :2], torch.zeros_like(true_cam[..., :1])], -1)
    ours = float(p_mpjpe(res.joints3d.double(), true_cam))
    assert ours < 0.6 * float(p_mpjpe(flat, true_cam)), ours
    # x, y in the camera frame come from the image, x_c = u / s (image origin on the optical axis),
    # up to the scale that orthography cannot tell from body size
    true_xy = true_cam[..., :2] + torch.tensor([320.0, 240.0], dtype=F64) / 150.0
    ours_xy = res.joints3d[..., :2].double()
    k = (ours_xy * true_xy).sum() / (ours_xy * ours_xy).sum()
    assert float((k * ours_xy - true_xy).norm(dim=-1).mean()) < 0.03
    assert res.responsibilities.shape[1] == prior.num_components
    torch.testing.assert_close(res.responsibilities.sum(1), torch.ones(len(res.theta), dtype=F64))


def _spy_solves(monkeypatch) -> list:
    """Record ``(directions, components)`` of every batched component solve of the solver."""
    import importlib

    solver = importlib.import_module("motionprior.reconstruct.solver")
    calls = []
    real = solver.component_posteriors

    def spy(st, terms, comps, *args, **kw):
        calls.append((st.E.shape[-1], comps.shape[1]))
        return real(st, terms, comps, *args, **kw)

    monkeypatch.setattr(solver, "component_posteriors", spy)
    return calls


def test_iter_screen_solves_one_component_in_full_and_changes_little(synth, walk, monkeypatch):
    prior, _, _ = synth
    y, true_cam = walk
    calls = _spy_solves(monkeypatch)
    opts = dict(ground_contact=False, exact_dim=60, top_components=4, exact_iters=1)
    screened = reconstruct(y, prior, iter_screen_dim=12, **opts)
    first = {c for c in calls}
    calls.clear()
    full = reconstruct(y, prior, iter_screen_dim=0, **opts)
    # the camera step: 4 components ranked in 12 directions, one solved in 60; the last: 4 in 60
    assert first == {(12, 4), (60, 1), (60, 4)}, first
    assert set(calls) == {(60, 4)}, set(calls)
    a, b = (float(p_mpjpe(r.joints3d.double(), true_cam)) for r in (screened, full))
    assert a < 1.2 * b + 0.005, (a, b)


def test_the_fast_preset_solves_fewer_hypotheses_and_components_and_still_lifts(synth, walk, monkeypatch):
    import importlib

    solver = importlib.import_module("motionprior.reconstruct.solver")
    prior, _, _ = synth
    y, true_cam = walk
    calls = []  # (directions, components, rows) per batched solve
    real = solver.component_posteriors

    def spy(st, terms, comps, *args, **kw):
        calls.append((st.E.shape[-1], comps.shape[1], comps.shape[0]))
        return real(st, terms, comps, *args, **kw)

    def rows(dim, width):
        return sum(r for d, c, r in calls if (d, c) == (dim, width))

    monkeypatch.setattr(solver, "component_posteriors", spy)
    default_cfg = ReconstructConfig(ground_contact=False, exact_prune_gap=0.0)  # every hypothesis to the last E-step
    default = reconstruct(y, prior, config=default_cfg)
    full, screen = default_cfg.exact_dim, default_cfg.exact_screen_dim
    # the default ranks all 8 in the screen's directions, then solves the best 2 in full (not
    # for the hypotheses far behind their window's best); its camera-update step solves one per
    # hypothesis in iter_dim directions, here the screen's
    assert default_cfg.iter_dim == screen
    assert {c for d, c, _ in calls if d == screen} == {8, 1} and rows(screen, 8) > rows(full, 2) > 0
    windows = rows(screen, 8) // 5
    assert rows(screen, 1) == 5 * windows
    calls.clear()
    fast = reconstruct(y, prior, config=ReconstructConfig.fast(ground_contact=False, exact_prune_gap=0.0))
    assert {c for d, c, _ in calls if d == screen} == {1}  # no ranking: its 3 components are solved in full
    assert rows(full, 3) == 3 * windows  # 3 hypotheses per window instead of 5
    flat = torch.cat([true_cam[..., :2], torch.zeros_like(true_cam[..., :1])], -1)
    assert float(p_mpjpe(fast.joints3d.double(), true_cam)) < 0.6 * float(p_mpjpe(flat, true_cam))
    assert fast.joints3d.shape == default.joints3d.shape


@pytest.mark.parametrize("screen_missing", [True, False])
def test_windows_with_missing_points_are_screened_or_solved_in_full(synth, walk, monkeypatch, screen_missing):
    import importlib

    solver = importlib.import_module("motionprior.reconstruct.solver")
    prior, _, _ = synth
    y, _ = walk
    y = y.clone()
    y[:12, 7] = float("nan")  # one joint missing in the first 12 frames: the first 3 windows
    calls = []
    real = solver.component_posteriors

    def spy(st, terms, comps, *args, **kw):
        calls.append((st.E.shape[-1], comps.shape[1], comps.shape[0]))
        return real(st, terms, comps, *args, **kw)

    monkeypatch.setattr(solver, "component_posteriors", spy)
    cfg = ReconstructConfig(ground_contact=False, exact_screen_missing=screen_missing, exact_prune_gap=0.0)
    reconstruct(y, prior, config=cfg)
    rows = lambda dim, width: sum(r for d, c, r in calls if (d, c) == (dim, width))
    # without the screen for them, the 3 windows with a missing point solve all 8 in full
    assert rows(cfg.exact_dim, 8) == (0 if screen_missing else 3 * cfg.keep_hypotheses)
    assert rows(cfg.exact_screen_dim, 8) >= rows(cfg.exact_dim, 2) > 0


def test_a_wider_contact_hysteresis_only_extends_the_contact_runs(synth, walk):
    prior, _, _ = synth
    y, _ = walk
    strict, wide = (reconstruct(y, prior, contact_hysteresis=h).contacts for h in (1.0, 2.5))
    assert not (strict & ~wide).any()  # the same runs, longer
    assert int(wide.sum()) > int(strict.sum()) > 0
    with pytest.raises(MotionPriorError, match="contact_hysteresis"):
        ReconstructConfig(contact_hysteresis=0.5)


def test_missing_points_ignore_their_values(synth, walk):
    prior, _, _ = synth
    y, _ = walk
    conf = torch.ones(40, 20)
    conf[5:15, 6] = 0.0
    conf[20:30, 13] = 0.0
    a = reconstruct(y, prior, confidence=conf, ground_contact=False)
    garbage = y.clone()
    garbage[conf == 0] = 1e6
    b = reconstruct(garbage, prior, confidence=conf, ground_contact=False)
    nan = y.clone()
    nan[conf == 0] = float("nan")
    c = reconstruct(nan, prior, ground_contact=False)
    torch.testing.assert_close(a.joints3d, b.joints3d)
    torch.testing.assert_close(a.joints3d, c.joints3d)
    assert (a.inlier_prob[conf == 0] == 0).all()


def test_outlier_point_gets_low_inlier_probability(synth, walk):
    prior, _, _ = synth
    y, _ = walk
    bad = y.clone()
    for t, j in ((20, 10), (21, 10), (22, 14), (23, 3)):
        bad[t, j] += torch.tensor([80.0, -60.0], dtype=F64)
    res = reconstruct(bad, prior, ground_contact=False)
    assert float(res.inlier_prob[20, 10]) < 0.2 and float(res.inlier_prob[22, 14]) < 0.2
    assert float(res.inlier_prob[20].median()) > 0.8
    plain = reconstruct(bad, prior, ground_contact=False, robust=False)
    truth = reconstruct(y, prior, ground_contact=False)
    from motionprior.metrics import mpjpe

    d_robust = mpjpe(res.joints3d[18:26], truth.joints3d[18:26])
    d_plain = mpjpe(plain.joints3d[18:26], truth.joints3d[18:26])
    assert d_robust < 0.8 * d_plain, (float(d_robust), float(d_plain))


def test_a_low_confidence_gives_a_point_up_sooner_only_where_it_disagrees(synth, walk):
    prior, _, _ = synth
    y, _ = walk
    bad = y.clone()
    bad[20, 10] += torch.tensor([6.0, -4.5], dtype=F64)  # 7.5 px off: kept at full confidence
    conf = torch.ones(40, 20)
    conf[20:22, 10] = 0.1  # frame 21's point is right
    sure = reconstruct(bad, prior, ground_contact=False)
    unsure = reconstruct(bad, prior, confidence=conf, ground_contact=False)
    assert float(sure.inlier_prob[20, 10]) > 0.9 and float(unsure.inlier_prob[20, 10]) < 0.8
    assert float(unsure.inlier_prob[21, 10]) > 0.99
    # without the outlier process a confidence is only a mask
    plain = [reconstruct(bad, prior, confidence=c, ground_contact=False, robust=False) for c in (None, conf)]
    torch.testing.assert_close(plain[0].joints3d, plain[1].joints3d)


def test_outlier_priors_from_confidence():
    from motionprior.reconstruct.api import outlier_priors

    cfg = ReconstructConfig(outlier_rate=0.05)
    conf = torch.tensor([[1.0, 0.5, 0.0, 0.2]], dtype=F64)
    torch.testing.assert_close(outlier_priors(conf, cfg), torch.tensor([[0.05, 0.525, 0.05, 0.81]], dtype=F64))
    assert outlier_priors(torch.tensor([[1.0, 0.0]], dtype=F64), cfg) is None  # a mask: the scalar rate
    assert outlier_priors(conf, ReconstructConfig(robust=False)) is None


def test_stitching_is_exact_on_identical_overlaps():
    g = torch.Generator().manual_seed(0)
    seq = torch.randn(30, 20, 3, generator=g, dtype=F64)
    starts = torch.tensor([0, 5, 10, 15, 19])
    windows = torch.stack([seq[s : s + 11] for s in starts.tolist()])
    out, var = blend(windows, starts, 30, torch.zeros(5, 11, 20, dtype=F64))
    torch.testing.assert_close(out, seq)
    torch.testing.assert_close(var, torch.zeros(30, 20, dtype=F64))


def test_the_hypothesis_choice_compares_windows_at_one_metric_scale():
    from motionprior.reconstruct.stitch import camera_points, transition_costs

    # two windows of one walk; the second window's hypothesis 1 is the same images explained by
    # a body 20 % bigger and further away (scale / 1.2): the same pose, not a flip
    m = generate_motion("walk", rng=np.random.default_rng(4), num_frames=13)
    X = torch.as_tensor(m.joints, dtype=F64)
    snip = torch.stack([X[0:11], X[2:13]])[:, None].repeat(1, 2, 1, 1, 1)      # (N=2, H=2, L, J, 3)
    snip[1, 1] *= 1.2
    theta = torch.full((2, 2), 0.7, dtype=F64)
    scale = torch.tensor([[150.0, 150.0], [150.0, 125.0]], dtype=F64)
    offset = torch.tensor([320.0, 240.0], dtype=F64).expand(2, 2, 2)
    starts = torch.tensor([0, 2])
    raw = transition_costs(camera_points(snip, theta, scale, offset), starts, 50.0)[0]
    one = transition_costs(camera_points(snip, theta, scale, offset, at_scale=150.0), starts, 50.0)[0]
    assert float(one[0, 0]) < 1e-9 and float(one[0, 1]) < 1e-9
    assert float(raw[0, 1]) > 100.0      # per-window scales make it look like another pose


def test_short_sequences_are_reconstructed(synth, walk):
    prior, _, _ = synth
    y, true_cam = walk
    res = reconstruct(y[:4], prior, ground_contact=False)
    assert res.joints3d.shape == (4, 20, 3) and torch.isfinite(res.joints3d).all()
    one = reconstruct(y[:1], prior, ground_contact=False)
    assert one.joints3d.shape == (1, 20, 3)


def test_bad_input_errors(synth, walk):
    prior, _, _ = synth
    y, _ = walk
    with pytest.raises(MotionPriorError, match=r"\(T, 20, 2\)"):
        reconstruct(y[:, :19], prior)
    with pytest.raises(MotionPriorError, match="every 2D point is missing"):
        reconstruct(torch.full((12, 20, 2), float("nan")), prior)
    h, w = 240.0, 320.0                            # normalised coordinates: the body spans < 1
    with pytest.raises(MotionPriorError, match=r"spans at most 0.\d+ px.*normalised coordinates\?"):
        reconstruct(y / torch.tensor([w, h], dtype=y.dtype), prior)
    with pytest.raises(MotionPriorError, match="confidence must be finite"):
        conf = torch.ones(40, 20)
        conf[0, 0] = float("nan")
        reconstruct(y, prior, confidence=conf)
    with pytest.raises(MotionPriorError, match=r"confidence must have shape"):
        reconstruct(y, prior, confidence=torch.ones(40, 19))
    other = SnippetPrior(PriorConfig(num_components=2, rank=2), SnippetLayout(11, 30.0, tuple(f"j{i}" for i in range(20))))
    with pytest.raises(MotionPriorError, match="not motionprior's 20 body points"):
        reconstruct(y, other)
    gappy = y.clone()
    gappy[:, 0] = float("nan")                     # a point missing in every frame: the span is of the rest
    with pytest.raises(MotionPriorError, match=r"spans at most 0.\d+ px"):
        reconstruct(gappy / torch.tensor([w, h], dtype=y.dtype), prior)
    with pytest.raises(MotionPriorError, match="not motionprior's 20 body points"):  # past the span check
        reconstruct(gappy, other)
    with pytest.raises(MotionPriorError, match=r"on the CPU .*buffers are on meta: pass prior.cpu\(\)"):
        reconstruct(y, copy.deepcopy(prior).to("meta"))
    with pytest.raises(MotionPriorError, match="sigma"):
        ReconstructConfig(sigma=0.0)


def test_autograd_refinement_raises_the_objective(synth, walk):
    from motionprior.reconstruct.refine import refine_map
    from motionprior.reconstruct.solver import objective

    prior, _, _ = synth
    y, _ = walk
    pt = PriorTensors.from_prior(prior)
    yb = y[:11].reshape(1, 220, 2)
    mask = torch.ones(1, 220, dtype=torch.bool)
    x0 = (pt.log_weights.exp()[:, None, None] * pt.means).sum(0)[None]
    cfg = ReconstructConfig(refine_steps=40)
    theta, s, v = torch.tensor([2.5], dtype=F64), torch.tensor([140.0], dtype=F64), yb.mean(1)
    out_std = torch.tensor([300.0], dtype=F64)
    before = objective(prior, x0, yb, mask, theta, s, v, cfg, out_std)
    *_, after = refine_map(prior, x0, theta, s, v, yb, mask, out_std, cfg, 40)
    assert torch.isfinite(after).all() and float(after) > float(before) + 100.0


def test_autograd_only_ablation_runs(synth, walk):
    prior, _, _ = synth
    y, true_cam = walk
    res = reconstruct(y[:15], prior, closed_form=False, refine_steps=20, ground_contact=False)
    assert res.joints3d.shape == (15, 20, 3) and torch.isfinite(res.joints3d).all()


def _per_point_posterior(pt, j, y, mask, theta, s, v, sigma):
    """Coefficient posterior of component ``j`` without leftover, summing over points directly."""
    from motionprior.camera import projection_matrix

    Pm = projection_matrix(theta, s)
    Bm = torch.einsum("ik,pkr->pir", Pm, pt.basis[j])[mask]                 # (P_obs, 2, r)
    r = (y - pt.means[j] @ Pm.T - v)[mask]
    gram = torch.einsum("pir,pis->rs", Bm, Bm) / sigma ** 2 + torch.diag(1 / pt.variances[j])
    h = torch.einsum("pir,pi->r", Bm, r) / sigma ** 2
    coeff = torch.linalg.solve(gram, h)
    n = 2 * int(mask.sum())
    C = torch.einsum("pir,r,qjr->piqj", Bm, pt.variances[j], Bm).reshape(n, n) + sigma ** 2 * torch.eye(n, dtype=F64)
    rr = r.reshape(-1)
    log_ev = -0.5 * (rr @ torch.linalg.solve(C, rr) + torch.logdet(C) + n * math.log(2 * math.pi))
    return coeff, log_ev


def test_fast_moment_e_step_equals_a_per_point_sum_without_leftover(synth):
    import dataclasses

    from motionprior.reconstruct.posterior import PriorMoments, moment_posteriors

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    pt0 = dataclasses.replace(pt, noise_var=torch.zeros_like(pt.noise_var))  # leftover off: exact
    g = torch.Generator().manual_seed(0)
    X = x[:3].double().reshape(3, 220, 3)
    th = torch.tensor([0.3, 1.5, 4.0], dtype=F64)
    s = torch.tensor([100.0, 150.0, 80.0], dtype=F64)
    v = torch.randn(3, 2, generator=g, dtype=F64) * 10
    y = project(X, th, s, v) + torch.randn(3, 220, 2, generator=g, dtype=F64)
    mask = torch.ones(3, 220, dtype=torch.bool)
    mask[1, 5:40] = False
    mask[2, 100] = False
    coeff, log_ev, _ = moment_posteriors(pt0, PriorMoments.from_tensors(pt0), y, mask, th, s, v, 2.0)
    for b in range(3):
        for j in (0, 3, 7):
            c_ref, ev_ref = _per_point_posterior(pt0, j, y[b], mask[b], th[b], s[b], v[b], 2.0)
            torch.testing.assert_close(coeff[b, j], c_ref, atol=1e-8, rtol=1e-8)
            torch.testing.assert_close(log_ev[b, j], ev_ref, atol=1e-6, rtol=1e-9)


def test_screening_rank_moves_the_left_out_directions_into_the_leftover(synth):
    from motionprior.reconstruct.posterior import PriorMoments, moment_posteriors

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    mom = PriorMoments.from_tensors(pt)
    X = x[:2].double().reshape(2, 220, 3)
    th, s, v = torch.tensor([0.3, 2.0], dtype=F64), torch.tensor([100.0, 150.0], dtype=F64), torch.zeros(2, 2, dtype=F64)
    y = project(X, th, s, v)
    mask = torch.ones(2, 220, dtype=torch.bool)
    mask[0, :30] = False
    full = moment_posteriors(pt, mom, y, mask, th, s, v, 2.0)
    same = moment_posteriors(pt, mom, y, mask, th, s, v, 2.0, rank=prior.rank)
    for a, b in zip(full, same):
        torch.testing.assert_close(a, b)
    coeff, log_ev, left = moment_posteriors(pt, mom, y, mask, th, s, v, 2.0, rank=5)
    assert (coeff[..., 5:] == 0).all() and (coeff[..., :5] != 0).any()
    assert (left >= full[2] - 1e-9).all() and (left > full[2]).any()  # left-out variance is added
    assert torch.isfinite(log_ev).all()


def test_prior_tensors_are_cached_until_the_prior_changes(synth):
    from motionprior.reconstruct.posterior import prior_tensors

    prior = SnippetPrior.from_checkpoint(synth[0].checkpoint())
    a, _ = prior_tensors(prior)
    assert prior_tensors(prior)[0] is a
    sub = prior_tensors(prior, 60)[2]
    assert prior_tensors(prior, 60)[2] is sub and sub.E.shape[-1] == 60
    with torch.no_grad():
        prior.means.add_(1.0)
    b, _ = prior_tensors(prior)
    assert b is not a and not torch.equal(b.means, a.means)


def test_starts_sharing_a_missing_pattern_share_its_sums_exactly(synth, monkeypatch):
    from motionprior.reconstruct import posterior
    from motionprior.reconstruct.posterior import PriorMoments, moment_posteriors

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    mom = PriorMoments.from_tensors(pt)
    g = torch.Generator().manual_seed(3)
    X = x[[3, 30, 60]].double().reshape(3, 220, 3)
    th = torch.rand(3, generator=g, dtype=F64) * 6
    s, v = torch.tensor([120.0, 90.0, 150.0], dtype=F64), torch.full((3, 2), 200.0, dtype=F64)
    mask = torch.rand(3, 220, generator=g) > 0.3
    mask[0] = True                                                  # a window with nothing missing
    H = 4                                                           # yaw starts per window
    yb, mb = project(X, th, s, v).repeat_interleave(H, 0), mask.repeat_interleave(H, 0)
    thb = th.repeat_interleave(H) + torch.arange(H, dtype=F64).repeat(3)
    sb, vb = s.repeat_interleave(H), v.repeat_interleave(H, 0)
    assert posterior._shared_patterns(~mb)
    for r0 in (5, None):
        shared = moment_posteriors(pt, mom, yb, mb, thb, sb, vb, 2.0, rank=r0)
        monkeypatch.setattr(posterior, "_shared_patterns", lambda flag: False)
        per_row = moment_posteriors(pt, mom, yb, mb, thb, sb, vb, 2.0, rank=r0)
        monkeypatch.undo()
        for a, b in zip(shared, per_row):
            torch.testing.assert_close(a, b)


def test_rows_grouped_by_their_count_of_missing_or_low_weight_points_match_row_by_row(synth):
    """Both E-steps pad the rows' lists of dropped points per group of similar counts: a batch
    of rows with 0 to 180 such points must give what each row gives alone."""
    from motionprior.reconstruct.exact import SubspaceTensors, exact_posteriors
    from motionprior.reconstruct.posterior import PriorMoments, moment_posteriors

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    mom, st = PriorMoments.from_tensors(pt), SubspaceTensors.from_tensors(pt, dim=40)
    g = torch.Generator().manual_seed(5)
    B = 40
    X = x[torch.arange(B) * 3].double().reshape(B, 220, 3)
    th = torch.rand(B, generator=g, dtype=F64) * 6
    s, v = 80 + 60 * torch.rand(B, generator=g, dtype=F64), torch.full((B, 2), 200.0, dtype=F64)
    y = project(X, th, s, v) + torch.randn(B, 220, 2, generator=g, dtype=F64)
    share = torch.linspace(0.0, 0.8, B)[torch.randperm(B, generator=g)][:, None]   # rows differ in count
    mask = torch.rand(B, 220, generator=g) >= share
    w = torch.where(torch.rand(B, 220, generator=g) < share, 0.5 * torch.rand(B, 220, generator=g, dtype=F64),
                    torch.ones(B, 220, dtype=F64))
    comps = torch.stack([torch.randperm(prior.num_components, generator=g)[:3] for _ in range(B)])
    batch = (moment_posteriors(pt, mom, y, mask, th, s, v, 2.0, comps=comps),
             exact_posteriors(pt, st, comps, y, w, th, s, v, 2.0))
    for b in range(B):
        one = slice(b, b + 1)
        alone = moment_posteriors(pt, mom, y[one], mask[one], th[one], s[one], v[one], 2.0, comps=comps[one])
        for mine, theirs in zip(batch[0], alone):
            torch.testing.assert_close(mine[one], theirs)
        post = exact_posteriors(pt, st, comps[one], y[one], w[one], th[one], s[one], v[one], 2.0)
        torch.testing.assert_close(batch[1].coeff[one], post.coeff)
        torch.testing.assert_close(batch[1].log_evidence[one], post.log_evidence)


@pytest.mark.parametrize("small", [1 << 21, 0])  # a small batch's gather, and the per-component loop
def test_leftover_variance_equals_a_per_point_sum(synth, monkeypatch, small):
    from motionprior.camera import projection_matrix
    from motionprior.reconstruct import posterior
    from motionprior.reconstruct.posterior import PriorMoments, moment_posteriors

    monkeypatch.setattr(posterior, "_SMALL", small)

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    X = x[:2].double().reshape(2, 220, 3)
    th, s, v = torch.tensor([0.4, 2.5], dtype=F64), torch.tensor([120.0, 90.0], dtype=F64), torch.zeros(2, 2, dtype=F64)
    y = project(X, th, s, v)
    mask = torch.ones(2, 220, dtype=torch.bool)
    mask[1, 40:90] = False
    comps = torch.tensor([[0, 5], [7, 2]])
    mom = PriorMoments.from_tensors(pt)
    for r0 in (4, prior.rank):
        coeff, log_ev, left = moment_posteriors(pt, mom, y, mask, th, s, v, 2.0, comps=comps, rank=r0)
        every = moment_posteriors(pt, mom, y, mask, th, s, v, 2.0, rank=r0)  # all components
        rows = torch.arange(2)[:, None]
        for mine, theirs in zip((coeff, log_ev, left), every):
            torch.testing.assert_close(mine, theirs[rows, comps])
        for b in range(2):
            Pu = projection_matrix(th[b], torch.tensor(1.0, dtype=F64))
            for c in range(2):
                j = int(comps[b, c])
                M = pt.basis[j]                                                    # (P, 3, r)
                cov = pt.noise_var[j] * (pt.point_cov - torch.einsum("pkr,plr->pkl", M, M))
                cov = cov + torch.einsum("pkr,plr,r->pkl", M[..., r0:], M[..., r0:], pt.variances[j, r0:])
                ref = sum(torch.trace(Pu @ cov[p] @ Pu.T) for p in range(220) if mask[b, p])
                ref = s[b] ** 2 * ref / (2 * mask[b].sum())
                torch.testing.assert_close(left[b, c], ref.clamp_min(0), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("small", [1 << 21, 0])
def test_component_snippets_equal_mean_plus_basis_times_coefficients(synth, monkeypatch, small):
    from motionprior.reconstruct import posterior
    from motionprior.reconstruct.posterior import component_snippets

    monkeypatch.setattr(posterior, "_SMALL", small)

    pt = PriorTensors.from_prior(synth[0])
    g = torch.Generator().manual_seed(3)
    comp = torch.tensor([3, 0, 3, 7, 1])
    coeff = torch.randn(5, pt.basis.shape[-1], generator=g, dtype=F64)
    ref = pt.means[comp] + torch.einsum("bpkr,br->bpk", pt.basis[comp], coeff)
    torch.testing.assert_close(component_snippets(pt, comp, coeff), ref)


def test_exact_screen_solves_the_screens_best_components_in_full(synth):
    from motionprior.reconstruct.solver import _exact

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, 60)
    small = st.leading(pt, 12)
    X = x[[5, 40, 90]].double().reshape(3, 220, 3)
    th, s = torch.tensor([1.1, 0.2, 3.0], dtype=F64), torch.tensor([150.0, 90.0, 200.0], dtype=F64)
    v = torch.tensor([[320.0, 240.0]] * 3, dtype=F64)
    y = project(X, th, s, v)
    w = torch.ones(3, 220, dtype=F64)
    w[2, :50] = 0.0
    comps = torch.arange(8).expand(3, 8)
    cfg = ReconstructConfig(exact_components=3)
    ranked = torch.tensor([True, True, False])  # the last one has all 8 solved in full
    out, log_post, snip, approx = _exact(pt, st, comps, y, w, th, s, v, cfg, 2, screen=small, ranked=ranked)
    assert not approx.any()  # one hypothesis per window: none is behind
    assert torch.equal(out, comps)
    screen = exact_posteriors(pt, small, comps, y, w, th, s, v, cfg.sigma)
    top = (pt.log_weights[comps] + screen.log_evidence).topk(3, dim=1).indices
    full = exact_posteriors(pt, st, comps, y, w, th, s, v, cfg.sigma)
    every = pt.log_weights[comps] + full.log_evidence
    for b in range(2):  # ranked: exactly the screen's best 3 are solved, the rest are -inf
        solved = torch.isfinite(log_post[b]).nonzero().flatten()
        assert torch.equal(solved.sort().values, top[b].sort().values)
        torch.testing.assert_close(log_post[b, solved], every[b, solved])
    torch.testing.assert_close(log_post[2], every[2])
    best = log_post.argmax(1)
    ar = torch.arange(3)
    torch.testing.assert_close(snip, subspace_snippets(pt, st, comps[ar, best], full.coeff[ar, best]))
    with pytest.raises(MotionPriorError, match="exact_components"):
        ReconstructConfig(exact_components=0)


def test_hypotheses_far_behind_their_window_keep_the_ranking_solve(synth):
    from motionprior.reconstruct.solver import _exact

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, 60)
    small = st.leading(pt, 12)
    X = x[[5, 5, 40, 40]].double().reshape(4, 220, 3)
    true = torch.tensor([1.1, 0.2], dtype=F64)
    y = project(X, true.repeat_interleave(2), torch.full((4,), 150.0, dtype=F64), torch.full((4, 2), 300.0, dtype=F64))
    # two windows of two hypotheses: the true yaw, and one off by 1.5 rad (far behind)
    th = torch.stack([true, true + 1.5], 1).flatten()
    s, v = torch.full((4,), 150.0, dtype=F64), torch.full((4, 2), 300.0, dtype=F64)
    w = torch.ones(4, 220, dtype=F64)
    comps = torch.arange(8).expand(4, 8)
    run = lambda gap: _exact(pt, st, comps, y, w, th, s, v, ReconstructConfig(exact_hypothesis_gap=gap), 2,
                             screen=small, group=2)
    _, lp_all, snip_all, none = run(0.0)
    _, lp, snip, approx = run(20.0)
    assert not none.any() and approx.tolist() == [False, True, False, True]
    rank = pt.log_weights[comps] + exact_posteriors(pt, small, comps, y, w, th, s, v, 2.0).log_evidence
    assert (rank[[0, 2]].max(1).values - rank[[1, 3]].max(1).values > 20).all()  # the wrong yaws are behind
    torch.testing.assert_close(lp[[0, 2]], lp_all[[0, 2]])  # the window's best: solved in full as before
    torch.testing.assert_close(snip[[0, 2]], snip_all[[0, 2]])
    few = exact_posteriors(pt, small, comps, y, w, th, s, v, 2.0)
    for b, lead in ((1, 0), (3, 2)):
        j = int(rank[b].argmax())
        torch.testing.assert_close(snip[b], subspace_snippets(pt, small, comps[b, j], few.coeff[b, j]))
        shift = lp_all[lead].max() - rank[lead].max()  # what the full solve changed at the window's best
        kept = torch.isfinite(lp[b])
        torch.testing.assert_close(lp[b, kept], rank[b, kept] + shift)
        assert int(kept.sum()) == ReconstructConfig().exact_components
    # the hypotheses a sequence keeps are solved again in full
    from motionprior.reconstruct.solver import resolve_snippets, solve_snippets

    mask = torch.ones(2, 220, dtype=torch.bool)
    yw = y[[0, 2]]
    cfg = lambda gap: ReconstructConfig(exact_dim=60, exact_screen_dim=12, exact_hypothesis_gap=gap, exact_prune_gap=0.0)
    hyp_all, hyp = (solve_snippets(prior, pt, yw, mask, cfg(gap), st=st) for gap in (0.0, 5.0))
    assert not hyp_all.approximate.any() and hyp.approximate.any()
    n, h = hyp.approximate.nonzero()[0].tolist()
    j = int((hyp_all.theta[n] - hyp.theta[n, h]).abs().argmin())  # the same camera (the gap does not move it)
    assert abs(float(hyp_all.theta[n, j] - hyp.theta[n, h])) < 1e-9
    assert int(hyp.component[n, h]) == int(hyp_all.component[n, j])
    assert not torch.allclose(hyp.snippet[n, h], hyp_all.snippet[n, j])
    idx = torch.zeros(2, dtype=torch.long)
    idx[n] = h
    torch.testing.assert_close(resolve_snippets(pt, st, hyp, idx, yw, cfg(5.0))[n], hyp_all.snippet[n, j])
    with pytest.raises(MotionPriorError, match="exact_hypothesis_gap"):
        ReconstructConfig(exact_hypothesis_gap=-1.0)


def _xy_error(res, true_cam):
    true_xy = true_cam[..., :2] + torch.tensor([320.0, 240.0], dtype=F64) / 150.0
    ours = res.joints3d[..., :2].double()
    k = (ours * true_xy).sum() / (ours * ours).sum()
    return float((k * ours - true_xy).norm(dim=-1).mean())


def test_clean_2d_gets_its_detail_back_and_noisy_2d_does_not(synth, walk):
    prior, _, _ = synth
    y, true_cam = walk
    opts = dict(ground_contact=False, fix_bone_lengths=False)
    off = reconstruct(y, prior, restore_detail=False, **opts)
    on = reconstruct(y, prior, **opts)
    assert on.detail is not None and off.detail is None
    assert on.detail.noise_px < 0.5 and on.detail.slow > 0.5
    assert _xy_error(on, true_cam) < 0.5 * _xy_error(off, true_cam)
    g = torch.Generator().manual_seed(0)
    noisy = y + 3.0 * torch.randn(y.shape, dtype=y.dtype, generator=g)
    res = reconstruct(noisy, prior, **opts)
    assert 2.4 < res.detail.noise_px < 3.6 and res.detail.fast < 0.1


def test_depth_smoothing_moves_depth_only(synth, walk):
    prior, _, _ = synth
    y, _ = walk
    opts = dict(ground_contact=False, fix_bone_lengths=False, restore_detail=False)
    raw = reconstruct(y, prior, depth_smooth_s=0.0, **opts).joints3d.double()
    smooth = reconstruct(y, prior, depth_smooth_s=0.1, **opts).joints3d.double()
    torch.testing.assert_close(raw[..., :2], smooth[..., :2])
    acc = lambda z: (z[2:] - 2 * z[1:-1] + z[:-2]).abs().mean()
    assert acc(smooth[..., 2]) < 0.8 * acc(raw[..., 2])
    with pytest.raises(MotionPriorError, match="depth_smooth_s"):
        reconstruct(y, prior, depth_smooth_s=-1.0)


def test_a_nearly_rejected_point_scores_like_a_rejected_one(synth):
    """The hypothesis score is continuous as a point's inlier weight goes to 0: the noise
    normalizer of weight w (log w) must not penalise a surely rejected outlier."""
    from motionprior.reconstruct.solver import em_score

    prior, x, _ = synth
    pt = PriorTensors.from_prior(prior)
    st = SubspaceTensors.from_tensors(pt, 60)
    X = x[[7]].double().reshape(1, 220, 3)
    th, s, v = torch.tensor([0.8], dtype=F64), torch.tensor([150.0], dtype=F64), torch.tensor([[320.0, 240.0]], dtype=F64)
    y = project(X, th, s, v)
    y[0, 30] += 80.0                                               # an outlier
    mask = torch.ones(1, 220, dtype=torch.bool)
    cfg = ReconstructConfig()
    out_std = torch.tensor([200.0], dtype=F64)
    scores, raw = [], []
    for w30 in (0.0, 1e-9, 1e-6):
        w = torch.ones(1, 220, dtype=F64)
        w[0, 30] = w30
        post = exact_posteriors(pt, st, torch.tensor([[0]]), y, w, th, s, v, cfg.sigma)
        lp = pt.log_weights[0] + post.log_evidence[:, 0]
        snip = subspace_snippets(pt, st, torch.tensor([0]), post.coeff[:, 0])
        resid = y - project(snip, th, s, v)
        scores.append(float(em_score(lp, w, mask, resid, cfg, out_std)))
        raw.append(float(lp))
    assert raw[0] - raw[1] > 15                                    # log(1e9): the raw evidence jumps
    assert abs(scores[0] - scores[1]) < 1e-3 and abs(scores[0] - scores[2]) < 1e-2


def test_the_camera_update_step_screens_only_in_fewer_directions_than_its_own(synth, walk, monkeypatch):
    prior, _, _ = synth
    y, _ = walk
    calls = _spy_solves(monkeypatch)
    # iter_dim below both screens: its E-step solves all 8 components in its own 20 directions
    res = reconstruct(y, prior, config=ReconstructConfig(ground_contact=False, iter_dim=20, iter_screen_dim=30))
    assert {c for d, c in calls if d == 20} == {8} and not any(d == 30 for d, _ in calls)
    assert torch.isfinite(res.joints3d).all()
    with pytest.raises(MotionPriorError, match="iter_dim"):
        ReconstructConfig(iter_dim=-1)
