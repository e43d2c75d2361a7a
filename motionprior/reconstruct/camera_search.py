"""The per-sequence estimate of a static pinhole camera's tilt and focal length.

A static camera has one pitch, one roll and one focal length for the whole sequence; every
window's snippet is seen through them. The estimate maximises

    sum over windows of the window's eq. (2) objective at its MAP snippet and camera
    + the ground term + log p(pitch) + log p(roll) + log p(log f),

where

* the windows' objectives say how well upright bodies of the prior explain the image from
  that viewpoint (a wrong pitch has to be paid for with a leaning body, a wrong focal length
  with a distorted one);
* the ground term says that all windows stand on one floor: the lens's height above each
  window's floor (the snippet's ``y = 0``, :func:`~motionprior.reconstruct.perspective.floor_heights`)
  is the same for all of them, to within the depth noise of a scale-based distance. A walk
  tilts the floor of a wrong camera across its depth and width; a person standing in place
  leaves it to the bodies;
* the priors: pitch around :data:`PITCH_PRIOR` (cameras look down a little more often than
  up), roll around 0, the focal length log-normal around the peers' guess
  ``sqrt(W^2 + H^2)`` (:data:`FOCAL_PRIOR_STD`), so that where the motion says nothing the
  guess is what comes back.

The windows are not re-solved for every candidate camera. Up to :data:`SEARCH_WINDOWS` windows
are solved (with the ``fast`` settings) at the current estimate and their snippets carried over
(:func:`rescore`): in each candidate's views a window's yaw, scale and offset are fitted anew,
then ``exact_iters + 1`` exact E-steps with its component, each followed by the depth correction
and the camera update; the score is taken in the image's own pixels. The candidates of one
quantity are scored together on a grid around the current estimate, and a parabola through the
best three moves it. Two rounds, a coarse grid and a fine one, each from a new solve at the
current estimate.

The windows' objectives enter with the weight :data:`BODY_WEIGHT`: their misfits are correlated
across points and overlapping windows, and at full weight their nats swamp the ground term and
the priors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from ..camera.models import PinholeCamera
from ..camera.pinhole import WindowViews, depth_ratios, perspective_project
from ..camera.orthographic import to_camera
from .camera_fit import refine_yaw
from .config import ReconstructConfig
from .exact import exact_posteriors, subspace_snippets
from .perspective import body_size, camera_tilt, floor_heights, window_points, world_up
from .robust import body_size as image_size_px, point_log_likelihood
from .windows import Prepared

#: Mean and std of the pitch prior, radians (positive looking down).
PITCH_PRIOR = (math.radians(5.0), math.radians(20.0))
#: Std of the roll prior, radians.
ROLL_PRIOR_STD = math.radians(8.0)
#: Std of the log focal length around the guess.
FOCAL_PRIOR_STD = 0.5
#: The floor's spread between windows (metres) beside their depth noise, and that noise as a
#: share of a window's distance.
FLOOR_STD, DEPTH_NOISE = 0.05, 0.04
#: Search offsets of each round: pitch and roll (radians), log focal length; a round scores
#: its offsets around the estimate of the round before.
PITCH_STEPS = (tuple(math.radians(d) for d in (-16.0, -12.0, -8.0, -4.0, 0.0, 4.0, 8.0, 12.0, 16.0)),
               tuple(math.radians(d) for d in (-2.0, 0.0, 2.0)))
ROLL_STEPS = (tuple(math.radians(d) for d in (-9.0, -6.0, -3.0, 0.0, 3.0, 6.0, 9.0)),
              tuple(math.radians(d) for d in (-1.5, 0.0, 1.5)))
FOCAL_STEPS = (tuple(math.log(v) for v in (0.6, 0.75, 0.87, 1.0, 1.15, 1.33, 1.65)),
               tuple(math.log(v) for v in (0.93, 1.0, 1.07)))
#: Windows the search looks at, at most (evenly spread over the sequence).
SEARCH_WINDOWS = 12
#: Weight of the windows' objectives in the camera's score: neighbouring windows share frames and
#: a snippet's misfit is correlated over its points, so their nats overstate what they know (the
#: weight measured on the real-camera protocol: docs/evaluation-notes.md).
BODY_WEIGHT = 0.1


@dataclass(frozen=True)
class Candidate:
    """A camera to score: focal length (pixels), pitch and roll (radians)."""

    focal: float
    pitch: float
    roll: float


def log_prior(c: Candidate, guess: float) -> float:
    """The camera's log prior (nats, up to a constant): see the module docstring."""
    mp, sp = PITCH_PRIOR
    return (-0.5 * ((c.pitch - mp) / sp) ** 2 - 0.5 * (c.roll / ROLL_PRIOR_STD) ** 2
            - 0.5 * (math.log(c.focal / guess) / FOCAL_PRIOR_STD) ** 2)


def rescore(prep: Prepared, prior, cfg: ReconstructConfig, camera: PinholeCamera, snippet: torch.Tensor,
            component: torch.Tensor, inlier: torch.Tensor, theta: torch.Tensor,
            cands: list[Candidate], windows: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """``(body, ground)``, each ``(len(cands),)`` nats: each candidate camera's windows' objectives
    and its ground term (module docstring), the windows' snippets carried over from a solve.

    Args:
        snippet: ``(N, P, 3)`` each window's MAP snippet (world canonical frame, metres);
            component ``(N,)``; inlier ``(N, P)`` its inlier weights; theta ``(N,)`` its yaw in
            the solve (the body's heading relative to the camera, in every view).
        windows: the windows (indices into ``prep``'s) that ``snippet`` and the others are of
            (all when ``None``).
    """
    from .solver import _fewer

    pt, st = prep.pt, prep.st
    st = _fewer(pt, st, cfg.iter_dim) or st  # the camera's score needs the pose only as far as its camera
    ys, ms = (prep.y, prep.m) if windows is None else (prep.y[windows], prep.m[windows])
    rates = prep.rate if windows is None or prep.rate is None else prep.rate[windows]
    N, P, _ = snippet.shape
    C = len(cands)
    L = prior.layout.length
    views = [WindowViews.of(ys, ms, c.focal, camera.center, camera_tilt(c.pitch, c.roll), L) for c in cands]
    stack = lambda f: torch.cat([f(v) for v in views])
    yv, tilt = stack(lambda v: v.points), stack(lambda v: v.tilt)
    focal = torch.tensor([c.focal for c in cands], dtype=snippet.dtype).repeat_interleave(N)
    # inliers as a mask: the camera's score needs no soft weights, and hard ones keep the
    # exact E-step's sums over points in its precomputed moments
    x, comp, w = snippet.repeat(C, 1, 1), component.repeat(C), inlier.repeat(C, 1)
    m = ms.repeat(C, 1)
    # a view's tilt is its rotation times the camera's, so a yaw is the body's heading relative
    # to the camera in every view: carried over as it is, then fitted again
    th, s, v = refine_yaw(x, yv, w, theta.repeat(C), 0.4, steps=17, tilt=tilt)
    iters = cfg.exact_iters + 1
    for it in range(iters):
        ratio = depth_ratios(x, th, s, focal, tilt=tilt)
        y = torch.where(m[..., None], yv * ratio[..., None], yv)
        post = exact_posteriors(pt, st, comp[:, None], y, w, th, s, v, cfg.sigma, tilt=tilt)
        x = subspace_snippets(pt, st, comp, post.coeff[:, 0])
        th, s, v = refine_yaw(x, y, w, th, 0.3 * 0.6 ** it, tilt=tilt)
    # scored in the image's own pixels: a view's pixels shrink off the axis, more so at a
    # shorter focal length, and would flatter a wide field of view
    size = body_size(x.reshape(C, N, L, -1, 3))                                # (C, N)
    norm = size.median(1, keepdim=True).values / size                           # one body size, as assemble's
    uv = torch.cat([perspective_project(window_points(x[k * N:(k + 1) * N].reshape(N, L, -1, 3),
                                                      th[k * N:(k + 1) * N], s[k * N:(k + 1) * N],
                                                      v[k * N:(k + 1) * N], views[k]), c.focal, camera.center)
                    for k, c in enumerate(cands)]).reshape(C * N, P, 2)
    resid = uv - ys.repeat(C, 1, 1)
    out_std = cfg.outlier_sigma * image_size_px(ys, ms).repeat(C)
    rate = cfg.outlier_rate if rates is None else rates.repeat(C, 1)
    ll, _ = point_log_likelihood(resid, cfg.sigma, rate if cfg.robust else 0.0,
                                 out_std if cfg.robust else None)
    ll = torch.where(m, ll, torch.zeros_like(ll)).sum(-1)
    lp = prior.log_prob(x.reshape(C * N, -1).to(prior.means.dtype)).to(ll.dtype)
    score = (ll + lp).reshape(C, N)
    floors = torch.stack([_floor_term(x[k * N:(k + 1) * N].reshape(N, L, -1, 3), th[k * N:(k + 1) * N],
                                      s[k * N:(k + 1) * N], v[k * N:(k + 1) * N], norm[k], views[k], cands[k])
                          for k in range(C)])
    return score.sum(1), floors


def _floor_term(snip, theta, scale, offset, norm, views: WindowViews, c: Candidate) -> torch.Tensor:
    """Log-likelihood (nats) that the windows stand on one floor: their floor heights' spread
    against :data:`FLOOR_STD` and each window's depth noise along the world's vertical (the
    windows at one body size: ``norm (N,)`` scales each about the lens)."""
    up = world_up(c.pitch, c.roll).to(scale.dtype)
    h = floor_heights(snip, theta, scale, offset, views, up) * norm             # (N,)
    if len(h) < 3:
        return torch.zeros((), dtype=scale.dtype)
    depth = views.focal / scale * norm
    ray = views.rotation.transpose(-1, -2)[..., :, 2]                           # each view's axis in the camera
    var = FLOOR_STD ** 2 + (DEPTH_NOISE * depth * (ray @ up)) ** 2
    wts = 1.0 / var
    mean = (wts * h).sum() / wts.sum()
    return -0.5 * (wts * (h - mean) ** 2).sum()


def _peak(offsets: list[float], scores: list[float]) -> float:
    """The offset of the maximum of a parabola through the best score and its neighbours (the
    best offset itself at the ends of the grid)."""
    i = max(range(len(scores)), key=lambda k: scores[k])
    if i == 0 or i == len(scores) - 1:
        return offsets[i]
    x0, x1, x2 = offsets[i - 1], offsets[i], offsets[i + 1]
    y0, y1, y2 = scores[i - 1], scores[i], scores[i + 1]
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
    if a >= 0:
        return x1
    return min(max(-b / (2 * a), x0), x2)


def estimate_camera(prep: Prepared, prior, cfg: ReconstructConfig, camera: PinholeCamera):
    """``(focal, pitch, roll, estimated)``: the camera's known values, the others estimated
    for the sequence (module docstring); ``estimated`` names the latter.

    One solve of at most :data:`SEARCH_WINDOWS` windows (the ``fast`` settings) at the camera's
    known values and the priors' means; then, per round of :data:`PITCH_STEPS` and the others,
    each unknown in turn scored on its grid around the current estimate with those windows'
    snippets carried over (:func:`rescore`) and moved to its parabola's peak.
    """
    from dataclasses import replace

    from .config import FAST
    from .pinhole import solve_views

    guess = camera.focal_guess
    cur = Candidate(camera.focal if camera.focal is not None else guess,
                    camera.pitch if camera.pitch is not None else PITCH_PRIOR[0],
                    camera.roll if camera.roll is not None else 0.0)
    free = [name for name, given in (("pitch", camera.pitch), ("roll", camera.roll), ("focal", camera.focal))
            if given is None]
    N = prep.starts.numel()
    if not free or N < 2:
        return cur.focal, cur.pitch, cur.roll, tuple(free)
    windows = torch.linspace(0, N - 1, min(N, SEARCH_WINDOWS)).round().long().unique()
    steps = {"pitch": PITCH_STEPS, "roll": ROLL_STEPS, "focal": FOCAL_STEPS}
    for r in range(len(PITCH_STEPS)):
        # the windows solved at the current estimate: carried over, a component chosen at a camera
        # far from the candidates' would hold each candidate back towards it
        sol = solve_views(prep, prior, replace(cfg, **FAST), camera, cur.focal, cur.pitch, cur.roll,
                          windows=windows)
        hyp = sol.hyp
        ar = torch.arange(hyp.theta.shape[0])
        best = hyp.objective.argmax(1)
        carried = dict(snippet=hyp.snippet[ar, best], component=hyp.component[ar, best],
                       inlier=hyp.inlier[ar, best], theta=hyp.theta[ar, best], windows=windows)
        for name in free:
            offsets = list(steps[name][r])
            if name == "pitch":
                make = lambda d, c=cur: Candidate(c.focal, max(-1.5, min(1.5, c.pitch + d)), c.roll)
            elif name == "roll":
                make = lambda d, c=cur: Candidate(c.focal, c.pitch, max(-1.5, min(1.5, c.roll + d)))
            else:
                make = lambda d, c=cur: Candidate(c.focal * math.exp(d), c.pitch, c.roll)
            cands = [make(d) for d in offsets]
            with torch.no_grad():
                body, ground = rescore(prep, prior, cfg, camera, cands=cands, **carried)
            total = [float(BODY_WEIGHT * b + g) + log_prior(c, guess) for b, g, c in zip(body, ground, cands)]
            cur = make(_peak(offsets, total))
    return cur.focal, cur.pitch, cur.roll, tuple(free)
