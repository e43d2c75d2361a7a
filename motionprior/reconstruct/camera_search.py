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

The windows are not re-solved from scratch for every candidate camera: the last full solve's
snippets are carried over (:func:`rescore`): each window's yaw, scale and offset are fitted
anew in the candidate's view, then ``exact_iters + 1`` exact E-steps with its component, each
followed by the depth correction and the camera update. The candidates of one quantity are
scored together, a parabola through the best three gives the estimate, and the windows are
solved again in full at the new camera; :data:`ROUNDS` such rounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from ..camera.models import PinholeCamera
from ..camera.pinhole import MIN_DEPTH_RATIO, WindowViews, perspective_project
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
#: Search offsets of one round: pitch and roll (degrees), log focal length.
PITCH_STEPS = tuple(math.radians(d) for d in (-12.0, -8.0, -4.0, 0.0, 4.0, 8.0, 12.0))
ROLL_STEPS = tuple(math.radians(d) for d in (-8.0, -4.0, 0.0, 4.0, 8.0))
FOCAL_STEPS = tuple(math.log(v) for v in (0.6, 0.75, 0.87, 1.0, 1.15, 1.33, 1.65))
#: Rounds of (search, full solve).
ROUNDS = 2
#: Weight of the windows' objectives in the camera's score: neighbouring windows share frames and
#: a snippet's misfit is correlated over its points, so their nats overstate what they know.
BODY_WEIGHT = 1.0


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
            cands: list[Candidate]) -> torch.Tensor:
    """``(len(cands),)`` nats: each candidate camera's score (module docstring, without the
    camera prior), the windows' snippets carried over from a solve.

    Args:
        snippet: ``(N, P, 3)`` each window's MAP snippet (world canonical frame, metres);
            component ``(N,)``; inlier ``(N, P)`` its inlier weights; theta ``(N,)`` its yaw in
            the solve (the body's heading relative to the camera, in every view).
    """
    pt, st = prep.pt, prep.st
    N, P, _ = snippet.shape
    C = len(cands)
    L = prior.layout.length
    views = [WindowViews.of(prep.y, prep.m, c.focal, camera.center, camera_tilt(c.pitch, c.roll), L) for c in cands]
    stack = lambda f: torch.cat([f(v) for v in views])
    yv, tilt = stack(lambda v: v.points), stack(lambda v: v.tilt)
    focal = torch.tensor([c.focal for c in cands], dtype=snippet.dtype).repeat_interleave(N)
    x, comp, w = snippet.repeat(C, 1, 1), component.repeat(C), inlier.repeat(C, 1)
    m = prep.m.repeat(C, 1)
    # a view's tilt is its rotation times the camera's, so a yaw is the body's heading relative
    # to the camera in every view: carried over as it is, then fitted again
    th, s, v = refine_yaw(x, yv, w, theta.repeat(C), 0.4, steps=17, tilt=tilt)
    iters = cfg.exact_iters + 1
    for it in range(iters):
        depth = to_camera(x, th, tilt=tilt)[..., 2]
        ratio = (1.0 + s[:, None] * depth / focal[:, None]).clamp_min(MIN_DEPTH_RATIO)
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
    resid = uv - prep.y.repeat(C, 1, 1)
    out_std = cfg.outlier_sigma * image_size_px(prep.y, prep.m).repeat(C)
    rate = cfg.outlier_rate if prep.rate is None else prep.rate.repeat(C, 1)
    ll, _ = point_log_likelihood(resid, cfg.sigma, rate if cfg.robust else 0.0,
                                 out_std if cfg.robust else None)
    ll = torch.where(m, ll, torch.zeros_like(ll)).sum(-1)
    lp = prior.log_prob(x.reshape(C * N, -1).to(prior.means.dtype)).to(ll.dtype)
    score = (ll + lp).reshape(C, N)
    floors = torch.stack([_floor_term(th[k * N:(k + 1) * N], s[k * N:(k + 1) * N], v[k * N:(k + 1) * N],
                                      norm[k], views[k], cands[k]) for k in range(C)])
    return BODY_WEIGHT * score.sum(1) + floors


def _floor_term(theta, scale, offset, norm, views: WindowViews, c: Candidate) -> torch.Tensor:
    """Log-likelihood (nats) that the windows stand on one floor: their floor heights' spread
    against :data:`FLOOR_STD` and each window's depth noise along the world's vertical (the
    windows at one body size: ``norm (N,)`` scales each about the lens)."""
    up = world_up(c.pitch, c.roll).to(scale.dtype)
    h = floor_heights(theta, scale, offset, views, up) * norm                   # (N,)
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
    for the sequence (module docstring); ``estimated`` names the latter."""
    from .pinhole import solve_views

    guess = camera.focal_guess
    cur = Candidate(camera.focal if camera.focal is not None else guess,
                    camera.pitch if camera.pitch is not None else 0.0,
                    camera.roll if camera.roll is not None else 0.0)
    free = [name for name, given in (("pitch", camera.pitch), ("roll", camera.roll), ("focal", camera.focal))
            if given is None]
    if not free or prep.starts.numel() < 2:
        return cur.focal, cur.pitch, cur.roll, tuple(free)
    search_cfg = cfg
    for _ in range(ROUNDS):
        sol = solve_views(prep, prior, search_cfg, camera, cur.focal, cur.pitch, cur.roll)
        hyp = sol.hyp
        ar = torch.arange(hyp.theta.shape[0])
        best = hyp.objective.argmax(1)
        carried = dict(snippet=hyp.snippet[ar, best], component=hyp.component[ar, best],
                       inlier=hyp.inlier[ar, best], theta=hyp.theta[ar, best])
        for name in free:
            if name == "pitch":
                offsets = list(PITCH_STEPS)
                make = lambda d: Candidate(cur.focal, cur.pitch + d, cur.roll)
            elif name == "roll":
                offsets = list(ROLL_STEPS)
                make = lambda d: Candidate(cur.focal, cur.pitch, cur.roll + d)
            else:
                offsets = list(FOCAL_STEPS)
                make = lambda d: Candidate(cur.focal * math.exp(d), cur.pitch, cur.roll)
            cands = [make(d) for d in offsets]
            with torch.no_grad():
                scores = rescore(prep, prior, cfg, camera, cands=cands, **carried)
            total = [float(sc) + log_prior(c, guess) for sc, c in zip(scores, cands)]
            cur = make(_peak(offsets, total))
            cur = Candidate(cur.focal, max(-1.5, min(1.5, cur.pitch)), max(-1.5, min(1.5, cur.roll)))
    return cur.focal, cur.pitch, cur.roll, tuple(free)
