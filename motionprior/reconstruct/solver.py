"""Per-snippet MAP of paper eq. (2): multi-start EM over components and camera, then autograd."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import torch

from ..camera import project
from .camera_fit import fit_scale_offset, refine_yaw
from .config import ReconstructConfig
from .exact import (SubspaceTensors, component_posteriors, effective_weights, exact_posteriors, image_terms,
                    subspace_snippets)
from .posterior import PriorMoments, PriorTensors, chunks, component_snippets, moment_posteriors
from .parallel import map_parts, window_parts
from .refine import refine_map
from .robust import body_size, point_log_likelihood


@dataclass
class Hypotheses:
    """``H`` camera hypotheses for each of ``N`` snippets (``P = L * J`` points).

    Attributes:
        theta, scale: ``(N, H)`` yaw (radians) and pixels per metre.
        offset: ``(N, H, 2)`` image translation, pixels.
        component: ``(N, H)`` chosen component.
        snippet: ``(N, H, P, 3)`` MAP snippet, metres, world canonical frame.
        objective: ``(N, H)`` log-posterior (robust log-likelihood + log prior), nats.
        inlier: ``(N, H, P)`` inlier probability of every point (0 where missing).
        responsibilities: ``(N, H, K)`` posterior component probabilities over the components
            solved in full (0 for the others).
        approximate: ``(N, H)`` bool: the snippet is the final E-step's ranking solution, in
            fewer directions (``exact_hypothesis_gap``); :func:`resolve_snippets` solves the
            hypotheses a sequence keeps in full.
        points: with a pinhole camera, ``(N, H, P, 2)``: each hypothesis's observations with
            its perspective undone (:func:`~motionprior.camera.pinhole.undo_perspective`), the
            ones its final E-step fitted; ``None`` for an orthographic camera (every
            hypothesis fits the input as it is).

    The posterior covariance is not kept (``(d, d)`` per hypothesis is most of the memory
    traffic); :func:`~motionprior.reconstruct.exact.chosen_point_variance` recomputes it for
    the hypotheses a sequence keeps.
    """

    theta: torch.Tensor
    scale: torch.Tensor
    offset: torch.Tensor
    component: torch.Tensor
    snippet: torch.Tensor
    objective: torch.Tensor
    inlier: torch.Tensor
    responsibilities: torch.Tensor
    approximate: torch.Tensor
    points: torch.Tensor | None = None


#: Batch elements whose :class:`~motionprior.reconstruct.exact.ImageTerms` are computed at once
#: (their ``(n, d, d)`` image moments are a few MB; per-call overheads dominate small batches,
#: the more so with two threads taking turns at the GIL).
_TERMS_BATCH = 128


def _exact(pt, st, comps, y, w, theta, scale, offset, cfg, chunk, screen=None, keep=None, ranked=None, group=1,
           skip=None, tilt=None):
    """The exact E-step (:func:`~motionprior.reconstruct.exact.exact_posteriors`) in chunks;
    keeps each element's best component.

    With ``screen`` (:class:`SubspaceTensors` in the leading directions of ``st``,
    :meth:`~motionprior.reconstruct.exact.SubspaceTensors.leading`), the components of the
    elements ``ranked`` (``(B,)`` bool, default all) are first ranked in that subspace, from the
    leading blocks of the same image terms, and only their best ``keep`` (default
    ``cfg.exact_components``) are solved in ``st``; the other elements' are all solved.

    The elements come in groups of ``group`` consecutive ones (the hypotheses of one window).
    With ``cfg.exact_hypothesis_gap > 0``, a ranked element whose best ranking score is more
    than that many nats behind its group's best keeps its ranking solve: its snippet is the
    best component's in the screen's directions, and its scores are the ranking's, shifted by
    the difference the full solve made to the group's best element (so they stay comparable).

    The image terms are computed for about :data:`_TERMS_BATCH` elements at a time (whole
    groups), the component solves per ``chunk`` elements (the rankings per ``4 * chunk``): the
    ``(chunk, C, d, d)`` precisions stay a few MB, and the calls few. With two threads, 8
    against 4 is about 1.1x faster on the benchmark's clean walk (five alternated runs each).

    Elements ``skip`` (``(B,)`` bool) are not solved: their rows of the results are left unset
    for the caller to fill. ``tilt``: ``(B, 3, 3)`` per-element camera tilts (instead of the
    config's ``pitch, roll``).

    Returns ``(comps (B, C), log_post (B, C), snippet (B, P, 3), approximate (B,))``;
    ``log_post`` is ``-inf`` for the components ranked out, ``approximate`` marks the elements
    that kept their ranking solve.
    """
    B, C = comps.shape
    keep = cfg.exact_components if keep is None else keep
    if screen is None or C <= keep:
        ranked = torch.zeros(B, dtype=torch.bool)
    elif ranked is None:
        ranked = torch.ones(B, dtype=torch.bool)
    lp = torch.full((B, C), -math.inf, dtype=pt.means.dtype)
    snip = torch.empty(B, *pt.means.shape[1:], dtype=pt.means.dtype)
    approx = torch.zeros(B, dtype=torch.bool)
    for outer in chunks(B, max(1, _TERMS_BATCH // group) * group):
        live = torch.arange(outer.start, outer.stop)  # this batch's elements to solve
        if skip is not None:
            live = live[~skip[outer]]
            if len(live) == 0:
                continue
        terms = image_terms(pt, st, y[live], w[live], theta[live], scale[live], offset[live], cfg.pitch, cfg.roll,
                            _rows(tilt, live))
        cand = comps[live]
        n = cand.shape[0]
        groups = []  # (rows of this batch, their terms, positions in their component lists to solve)
        kept_back = None  # (rows that keep their ranking solve, their group's best row, its ranking score)
        for on in (True, False):
            rows = (ranked[live] == on).nonzero().flatten()
            if len(rows) == 0:
                continue
            sub = terms if len(rows) == n else terms[rows]  # indexing copies the (n, d, d) terms
            if on:
                few = sub.leading(screen.E.shape[-1])
                posts = [component_posteriors(screen, few[i], cand[rows[i]], cfg.sigma) for i in chunks(len(rows), 4 * chunk)]
                lp_few = torch.cat([p.log_evidence for p in posts]) + pt.log_weights[cand[rows]]
                pos = lp_few.topk(keep, dim=1).indices
                top, best = lp_few.max(1)
                lead = _group_best(top, live[rows], group)
                gap = cfg.exact_hypothesis_gap
                behind = top < top[lead] - gap if gap > 0 and group > 1 else torch.zeros_like(top, dtype=torch.bool)
                if bool(behind.any()):
                    coeff = torch.cat([p.coeff for p in posts])
                    a, f = behind.nonzero().flatten(), (~behind).nonzero().flatten()
                    r = live[rows[a]]
                    approx[r] = True
                    lp[r[:, None], pos[a]] = lp_few[a[:, None], pos[a]]
                    snip[r] = subspace_snippets(pt, screen, cand[rows[a], best[a]], coeff[a, best[a]])
                    kept_back = (r, live[rows[lead[a]]], top[lead[a]])
                    rows, sub, pos = rows[f], sub[f], pos[f]
                groups.append((rows, sub, pos))
            else:
                groups.append((rows, sub, torch.arange(C).expand(len(rows), C)))
        for rows, sub, pos in groups:
            js = cand[rows].gather(1, pos)
            for inner in chunks(len(rows), chunk):
                r, j = live[rows[inner]], js[inner]
                post = component_posteriors(st, sub[inner], j, cfg.sigma)
                log_post = pt.log_weights[j] + post.log_evidence
                best = log_post.argmax(1)
                ar = torch.arange(len(best))
                lp[r[:, None], pos[inner]] = log_post
                snip[r] = subspace_snippets(pt, st, j[ar, best], post.coeff[ar, best])
        if kept_back is not None:  # to the full solve's scale: what it changed at the group's best
            r, ref, ref_score = kept_back
            lp[r] += (lp[ref].max(1).values - ref_score)[:, None]
    return comps, lp, snip, approx


def _rows(t: torch.Tensor | None, idx):
    """``t[idx]``, or ``None`` for ``None``: per-element tensors that only some cameras have."""
    return None if t is None else t[idx]


def _group_best(score, rows, group):
    """``(n,)`` for elements ``rows`` with ``score``: the position of the best-scoring element
    of each one's group (``rows // group``; the first of ties)."""
    _, inv = torch.unique(torch.div(rows, group, rounding_mode="floor"), return_inverse=True)
    top = torch.full((int(inv.max()) + 1,), -math.inf, dtype=score.dtype).scatter_reduce(0, inv, score, "amax")
    at_top = score == top[inv]
    pos = torch.arange(len(score))
    first = torch.full_like(top, len(score), dtype=torch.long).scatter_reduce(0, inv[at_top], pos[at_top], "amin")
    return first[inv]


def _moments(pt, mom, comps, y, mask, theta, scale, offset, cfg, chunk, rank=None, tilt=None):
    """:func:`moment_posteriors` in chunks over the batch, concatenated."""
    parts = [moment_posteriors(pt, mom, y[c], mask[c], theta[c], scale[c], offset[c], cfg.sigma,
                               cfg.pitch, cfg.roll, comps[c], rank, tilt=_rows(tilt, c))
             for c in chunks(y.shape[0], 16 * chunk)]
    return tuple(torch.cat([p[i] for p in parts]) for i in range(3))


def _robust_weights(x, y, mask, theta, scale, offset, cfg, out_std, extra_var=None, rate=None, tilt=None):
    resid = y - project(x, theta, scale, offset, cfg.pitch, cfg.roll, tilt=tilt)
    rate = cfg.outlier_rate if rate is None else rate
    ll, p_in = point_log_likelihood(resid, cfg.sigma, rate if cfg.robust else 0.0,
                                    out_std if cfg.robust else None, extra_var)
    return torch.where(mask, ll, torch.zeros_like(ll)), torch.where(mask, p_in, torch.zeros_like(p_in))


def objective(prior, x, y, mask, theta, scale, offset, cfg, out_std, rate=None, tilt=None):
    """Log-posterior of eq. (2) with the robust likelihood at snippets ``x``: ``(B,)`` nats.

    Used by the autograd refinement, where ``x`` is free in all ``D`` dimensions. ``rate``:
    ``(B, P)`` per-point outlier priors (``cfg.outlier_rate`` when ``None``); ``tilt``:
    ``(B, 3, 3)`` per-element camera tilts instead of the config's.
    """
    ll, _ = _robust_weights(x, y, mask, theta, scale, offset, cfg, out_std, rate=rate, tilt=tilt)
    return ll.sum(-1) + prior.log_prob(x.reshape(x.shape[0], -1).to(prior.means.dtype)).to(ll.dtype)


def em_score(log_post: torch.Tensor, w: torch.Tensor, mask: torch.Tensor, resid: torch.Tensor,
             cfg: ReconstructConfig, out_std: torch.Tensor, rate: torch.Tensor | None = None) -> torch.Tensor:
    """Score of a hypothesis after EM, ``(B,)`` nats: the component's log-evidence of the
    inliers (with the leftover variance integrated out) plus the outlier process's share.

    The evidence gives a point of weight ``w`` the noise ``sigma^2 / w``, whose normalizer
    ``-log(2 pi sigma^2 / w)`` goes to minus infinity as ``w`` goes to 0: a near-certain outlier
    would cost a hypothesis more the more surely it is rejected. The EM's expected complete-data
    log-likelihood weighs the inlier density's log by ``w`` instead (``-w log(2 pi sigma^2)``);
    the two differ by a constant per point, which is added here.

    Args:
        log_post: ``(B,)`` ``log pi_j + log p(y | j, camera)`` under the inlier weights ``w``
            (as :func:`~motionprior.reconstruct.exact.exact_posteriors` takes them).
        w, mask: ``(B, P)``; resid: ``(B, P, 2)`` image residuals of the MAP snippet.
        rate: ``(B, P)`` per-point outlier priors (``cfg.outlier_rate`` when ``None``).
    """
    if not cfg.robust or cfg.outlier_rate <= 0:
        return log_post
    so = out_std[:, None]
    rate = torch.as_tensor(cfg.outlier_rate if rate is None else rate, dtype=resid.dtype)
    log_out = torch.log(rate) - 0.5 * (resid * resid).sum(-1) / so ** 2 - torch.log(2 * math.pi * so ** 2)
    extra = (1 - w) * log_out + w * torch.log1p(-rate)
    w_eff = effective_weights(w)
    norm = math.log(2 * math.pi * cfg.sigma ** 2)
    soft = mask & (w_eff > 0) & (w_eff < 1)
    fix = torch.where(soft, (norm - torch.log(w_eff.clamp_min(1e-300))) - w_eff * norm, torch.zeros_like(w))
    return log_post + torch.where(mask, extra, torch.zeros_like(extra)).sum(-1) + fix.sum(-1)


def _distinct_best(theta: torch.Tensor, score: torch.Tensor, keep: int, min_gap: float = 0.35):
    """Indices ``(N, keep)`` of the best-scoring hypotheses whose yaws differ by > ``min_gap``
    (greedy in score order; where fewer are distinct, the best fills the rest)."""
    order = score.argsort(1, descending=True)
    N, H = score.shape
    yaw = theta.gather(1, order)                                       # in score order
    picked = torch.zeros(N, H, dtype=torch.bool)
    count = torch.zeros(N, dtype=torch.long)
    for i in range(H):  # one step per rank, all windows at once
        gap = (torch.remainder(yaw[:, i, None] - yaw[:, :i] + math.pi, 2 * math.pi) - math.pi).abs()
        ok = ((gap > min_gap) | ~picked[:, :i]).all(1) & (count < keep)
        picked[:, i] = ok
        count += ok
    chosen = order[:, :1].repeat(1, keep)
    rows, cols = picked.nonzero(as_tuple=True)
    chosen[rows, picked.cumsum(1)[rows, cols] - 1] = order[rows, cols]
    return chosen


def solve_snippets(prior, pt: PriorTensors, y: torch.Tensor, mask: torch.Tensor,
                   cfg: ReconstructConfig, chunk: int = 8, mom: PriorMoments | None = None,
                   st: SubspaceTensors | None = None, weights0: torch.Tensor | None = None,
                   outlier_prior: torch.Tensor | None = None, tilt: torch.Tensor | None = None,
                   focal: float | None = None) -> Hypotheses:
    """MAP snippets with their cameras for every window.

    Multi-start EM: an all-component E-step at every start yaw (in each component's leading
    ``screen_rank`` directions) screens the components; the next E-steps use the screened ones
    in full rank, each followed by a closed-form camera update and new inlier weights, with the
    inlier noise annealed from broad to ``sigma``. The losing starts are dropped after two
    iterations. A last, exact E-step (dense component covariances) gives the snippets.

    Args:
        prior: the :class:`~motionprior.SnippetPrior`.
        pt: its :class:`PriorTensors`; mom, st: its :class:`PriorMoments` and
            :class:`~motionprior.reconstruct.exact.SubspaceTensors` (computed when ``None``).
        y: ``(N, P, 2)`` pixels; mask: ``(N, P)`` bool, observed points.
        cfg: options.
        weights0: ``(N, P)`` inlier weights of the first E-step (``mask`` when ``None``), e.g.
            without the points :func:`~motionprior.reconstruct.outliers.temporal_outliers` flags.
        outlier_prior: ``(N, P)`` each point's prior outlier probability (``cfg.outlier_rate``
            for all when ``None``), e.g. from a detector's confidence.
        tilt: ``(N, 3, 3)`` each window's camera tilt (default: the config's ``pitch, roll``).
        focal: a pinhole camera's focal length, pixels. ``y`` are then each window's
            virtual-view points (:class:`~motionprior.camera.pinhole.WindowViews`, principal
            point at 0), and after every camera update each hypothesis's points are corrected
            for the depths of its snippet (:func:`~motionprior.camera.pinhole.undo_perspective`):
            for fixed depths the projection is the orthographic one at the snippet's own depth,
            so every E-step keeps its closed form.

    The windows are independent: with ``cfg.workers`` threads they are solved in that many
    contiguous parts at once (the same result as one part, to float rounding).

    Returns:
        :class:`Hypotheses` with ``cfg.keep_hypotheses`` per snippet.
    """
    st = SubspaceTensors.from_tensors(pt, cfg.exact_dim) if st is None else st
    mom = PriorMoments.from_tensors(pt) if mom is None else mom
    parts = window_parts(y.shape[0], cfg.workers, y.device)
    if len(parts) > 1:  # the shared caches, filled before the threads read them
        for dim in (cfg.exact_screen_dim, cfg.iter_screen_dim, cfg.iter_dim):
            _fewer(pt, st, dim)
        mom.leading_basis(cfg.screen_rank)
    part = lambda sl: _solve_windows(prior, pt, y[sl], mask[sl], cfg, chunk, mom, st, _rows(weights0, sl),
                                     _rows(outlier_prior, sl), _rows(tilt, sl), focal)
    done = map_parts(part, parts)
    if len(done) == 1:
        return done[0]
    return Hypotheses(*(None if getattr(done[0], f.name) is None else torch.cat([getattr(h, f.name) for h in done])
                        for f in fields(Hypotheses)))


def _fewer(pt, st: SubspaceTensors, dim: int) -> SubspaceTensors | None:
    """The prior in ``st``'s first ``dim`` directions (cached with ``st``), or ``None`` unless
    ``0 < dim <`` its own count."""
    return st.leading(pt, dim) if 0 < dim < st.E.shape[-1] else None


def _solve_windows(prior, pt, y, mask, cfg, chunk, mom, st, weights0, outlier_prior, tilt=None,
                   focal=None) -> Hypotheses:
    """:func:`solve_snippets` of one part of the windows, in this thread."""
    dt = pt.means.dtype
    N, P, _ = y.shape
    H = cfg.num_yaw_starts
    K = pt.means.shape[0]
    y = torch.where(mask[..., None], y.to(dt), torch.zeros_like(y, dtype=dt))
    yb, mb = y.repeat_interleave(H, 0), mask.repeat_interleave(H, 0)          # (B, P, ...)
    tb = None if tilt is None else tilt.to(dt).repeat_interleave(H, 0)        # (B, 3, 3)
    yv = yb  # a pinhole camera's virtual-view points, before each hypothesis's depth correction
    if focal is not None:
        from ..camera.pinhole import undo_perspective

        correct = lambda x, theta, scale: torch.where(
            mb[..., None], undo_perspective(yv, x, theta, scale, focal, tilt=tb), yv)
    theta = (torch.arange(H, dtype=dt) * (2 * math.pi / H)).repeat(N)
    out_std = cfg.outlier_sigma * body_size(yb, mb)
    rate = None if outlier_prior is None else outlier_prior.to(dt).repeat_interleave(H, 0)
    x0 = (pt.log_weights.exp()[:, None, None] * pt.means).sum(0).expand(N * H, P, 3)
    q0 = project(x0, theta, torch.ones_like(theta), torch.zeros(N * H, 2, dtype=dt), cfg.pitch, cfg.roll, tilt=tb)
    w = mb.to(dt) if weights0 is None else weights0.to(dt).repeat_interleave(H, 0) * mb
    scale, offset = fit_scale_offset(q0, yb, w)
    comps = torch.arange(K).expand(N * H, K)
    half = 0.4
    ar = torch.arange(N * H)
    if not cfg.closed_form:  # the autograd-only ablation: from the mean snippet at every start
        x, theta, scale, offset, obj = refine_map(prior, x0, theta, scale, offset, yb, mb, out_std, cfg,
                                                  cfg.refine_steps, rate, tilt=tb)
        if focal is not None:  # the depths of the refined snippets, then their camera again
            yb = correct(x, theta, scale)
            x, theta, scale, offset, obj = refine_map(prior, x, theta, scale, offset, yb, mb, out_std, cfg,
                                                      cfg.refine_steps, rate, tilt=tb)
        _, inlier = _robust_weights(x, yb, mb, theta, scale, offset, cfg, out_std, rate=rate, tilt=tb)
        resp = prior.responsibilities(x.reshape(N * H, -1).to(prior.means.dtype)).to(dt)
        return _keep(N, H, cfg, theta, scale, offset, resp.argmax(1), x, obj, inlier, resp,
                     torch.zeros(N * H, dtype=torch.bool), None if focal is None else yb)
    final_cfg = cfg
    log_post = None
    for it in range(cfg.em_iters):
        # anneal the inlier noise: broad early, so that a wrong start or an outlier cannot lock in
        cfg = replace(final_cfg, sigma=final_cfg.sigma * max(1.0, 8.0 * 0.5 ** it))
        hard = mb & (w > 0.5)  # the fast E-step takes inliers as a mask
        coeff, log_ev, left = _moments(pt, mom, comps, yb, hard, theta, scale, offset, cfg, chunk,
                                       cfg.screen_rank if it == 0 else None, tilt=tb)
        log_post = pt.log_weights[comps] + log_ev
        if it == 0:  # screen: later iterations look at the likeliest components only
            top = log_post.topk(min(cfg.screen_components, K), dim=1).indices
            comps, log_post, coeff, left = (t[ar[:, None], top] for t in (comps, log_post, coeff, left))
        best = log_post.argmax(1)
        j = comps[ar, best]
        x = component_snippets(pt, j, coeff[ar, best])
        extra = left[ar, best][:, None].expand(-1, P)
        theta, scale, offset = refine_yaw(x, yb, w, theta, half, pitch=cfg.pitch, roll=cfg.roll, tilt=tb)
        half *= 0.6
        if focal is not None:
            yb = correct(x, theta, scale)
        _, p_in = _robust_weights(x, yb, mb, theta, scale, offset, cfg, out_std, extra, rate, tilt=tb)
        w = p_in if cfg.robust else mb.to(dt)
        if it == min(1, cfg.em_iters - 1) and cfg.keep_hypotheses < H:  # drop the starts that lost
            keep = _distinct_best(theta.reshape(N, H), log_post.max(1).values.reshape(N, H), cfg.keep_hypotheses)
            sel = (torch.arange(N)[:, None] * H + keep).flatten()
            yb, mb, w, theta, scale, offset, out_std, comps, log_post = (
                t[sel] for t in (yb, mb, w, theta, scale, offset, out_std, comps, log_post))
            rate, tb, yv = _rows(rate, sel), _rows(tb, sel), yv[sel]
            H = cfg.keep_hypotheses
            ar = torch.arange(N * H)
    cfg = final_cfg
    comps = comps.gather(1, log_post.topk(min(cfg.top_components, comps.shape[1]), dim=1).indices)
    fewer = lambda dim: _fewer(pt, st, dim)
    screen = fewer(cfg.exact_screen_dim)
    # exact EM: the dense-covariance E-step, then the camera and the weights again; these steps
    # only move the camera, so they work in iter_dim directions, and one component each, the best
    # in fewer directions, is solved in them
    iter_st = fewer(cfg.iter_dim) or st
    narrower = lambda sub: sub if sub is not None and sub.E.shape[-1] < iter_st.E.shape[-1] else None
    iter_screen, iter_keep = narrower(fewer(cfg.iter_screen_dim)), 1
    if iter_screen is None:
        iter_screen, iter_keep = narrower(screen), None
    lp_iter = None
    for _ in range(cfg.exact_iters):
        _, lp_iter, x, _ = _exact(pt, iter_st, comps, yb, w, theta, scale, offset, cfg, chunk, screen=iter_screen,
                                  keep=iter_keep, tilt=tb)
        theta, scale, offset = refine_yaw(x, yb, w, theta, half, pitch=cfg.pitch, roll=cfg.roll, tilt=tb)
        half *= 0.6
        if focal is not None:
            yb = correct(x, theta, scale)
        if cfg.robust:
            w = _robust_weights(x, yb, mb, theta, scale, offset, cfg, out_std, rate=rate, tilt=tb)[1]
    prune = None
    if lp_iter is not None and cfg.exact_prune_gap > 0 and H > 1:
        # far behind after the camera update: kept out of the final E-step. Eq. (2) itself: the
        # EM's scores move with the inlier weights that update changed
        with torch.no_grad():
            score_iter = objective(prior, x, yb, mb, theta, scale, offset, cfg, out_std, rate, tilt=tb)
        best_iter = score_iter.view(N, H).max(1)
        prune = score_iter < best_iter.values.repeat_interleave(H) - cfg.exact_prune_gap
        if bool(prune.any()):
            x_iter, leader = x, (torch.arange(N) * H + best_iter.indices).repeat_interleave(H)
        else:
            prune = None
    comps, log_post, x, approx = _exact(pt, st, comps, yb, w, theta, scale, offset, cfg, chunk, screen=screen,
                                        ranked=None if cfg.exact_screen_missing else mb.all(1), group=H, skip=prune,
                                        tilt=tb)
    if prune is not None:  # they keep the camera update's solve, and are solved in full if stitching keeps one
        log_post[prune], x[prune], approx[prune] = lp_iter[prune], x_iter[prune], True
    best = log_post.argmax(1)
    comp = comps[ar, best]
    resid = yb - project(x, theta, scale, offset, cfg.pitch, cfg.roll, tilt=tb)
    obj = em_score(log_post[ar, best], w, mb, resid, cfg, out_std, rate)
    if prune is not None:  # on the final step's scale: what it changed at the window's leader
        ref = leader[prune]
        obj[prune] = score_iter[prune] + (obj[ref] - score_iter[ref])
    full_resp = torch.zeros(N * H, K, dtype=dt)
    full_resp.scatter_(1, comps, torch.softmax(log_post, 1))
    inlier = w
    if cfg.refine_steps:  # from the EM's MAP, which the exact prior density rates sanely
        x, theta, scale, offset, obj = refine_map(prior, x, theta, scale, offset, yb, mb, out_std, cfg,
                                                  cfg.refine_steps, rate, tilt=tb)
        _, inlier = _robust_weights(x, yb, mb, theta, scale, offset, cfg, out_std, rate=rate, tilt=tb)
        approx = torch.zeros_like(approx)  # refined in all directions
    return _keep(N, H, cfg, theta, scale, offset, comp, x, obj, inlier, full_resp, approx,
                 None if focal is None else yb)


def _keep(N, H, cfg, theta, scale, offset, comp, x, obj, inlier, resp, approx, points=None) -> Hypotheses:
    """The best distinct hypotheses of every snippet."""
    shape = lambda t: t.reshape(N, H, *t.shape[1:])
    keep = _distinct_best(shape(theta), shape(obj), min(cfg.keep_hypotheses, H))
    pick = lambda t: None if t is None else shape(t)[torch.arange(N)[:, None], keep]
    return Hypotheses(pick(theta), pick(scale), pick(offset), pick(comp), pick(x), pick(obj),
                      pick(inlier), pick(resp), pick(approx), pick(points))


def resolve_snippets(pt, st, hyp: Hypotheses, idx: torch.Tensor, y: torch.Tensor, cfg: ReconstructConfig,
                     tilt: torch.Tensor | None = None) -> torch.Tensor:
    """The snippets ``(N, P, 3)`` of hypotheses ``idx (N,)`` (one per snippet), those marked
    ``approximate`` solved again in full with their component, camera and inlier weights.

    Args:
        y: ``(N, P, 2)`` pixels (missing points carry weight 0 in ``hyp.inlier``); with a
            pinhole camera each hypothesis's own :attr:`Hypotheses.points` are used instead.
        tilt: ``(N, 3, 3)`` each window's camera tilt (default: the config's).
    """
    ar = torch.arange(len(idx))
    if hyp.points is not None:
        y = hyp.points[ar, idx]
    snip = hyp.snippet[ar, idx].clone()
    redo = hyp.approximate[ar, idx].nonzero().flatten()
    if len(redo):
        h = idx[redo]
        comp = hyp.component[redo, h][:, None]
        post = exact_posteriors(pt, st, comp, y[redo], hyp.inlier[redo, h], hyp.theta[redo, h], hyp.scale[redo, h],
                                hyp.offset[redo, h], cfg.sigma, cfg.pitch, cfg.roll, tilt=_rows(tilt, redo))
        snip[redo] = subspace_snippets(pt, st, comp[:, 0], post.coeff[:, 0]).to(snip.dtype)
    return snip
