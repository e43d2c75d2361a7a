"""L-BFGS with a strong-Wolfe line search for the tracker's small parameter vectors, in numpy.

The fit of one frame minimises over 34 parameters per pyramid level with about 25 objective
evaluations. ``torch.optim.LBFGS`` keeps its history and line search in torch tensors: on a
34-vector its bookkeeping took about a sixth of the torch ops of a tracked frame, each costing
its dispatch overhead, not arithmetic. Here the same algorithm (Nocedal & Wright, Algorithms
7.4, 3.5 and 3.6, with cubic interpolation) runs in float64 numpy; the objective and its
gradient still come from autograd.

Shapes: ``n`` parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: ``fun(x (n,)) -> (f, g (n,))``: the objective and its gradient.
Objective = Callable[[np.ndarray], tuple[float, np.ndarray]]


def _cubic_minimum(a: float, fa: float, ga: float, b: float, fb: float, gb: float, lo: float, hi: float) -> float:
    """Minimiser of the cubic with values ``fa, fb`` and slopes ``ga, gb`` at ``a, b``, clipped to
    ``[lo, hi]``; the middle of ``[lo, hi]`` where the cubic has no minimum."""
    if a == b:
        return 0.5 * (lo + hi)
    d1 = ga + gb - 3.0 * (fa - fb) / (a - b)
    disc = d1 * d1 - ga * gb
    if not disc >= 0:  # also NaN
        return 0.5 * (lo + hi)
    d2 = math.sqrt(disc)
    if a > b:
        a, fa, ga, b, fb, gb = b, fb, gb, a, fa, ga
    den = gb - ga + 2.0 * d2
    if den == 0:
        return 0.5 * (lo + hi)
    return min(max(b - (b - a) * (gb + d2 - d1) / den, lo), hi)


def strong_wolfe(fun: Objective, x: np.ndarray, f0: float, g0: np.ndarray, d: np.ndarray, t: float,
                 max_evals: int, c1: float = 1e-4, c2: float = 0.9, tolerance: float = 1e-9):
    """A step ``t`` along ``d`` from ``x`` meeting the strong Wolfe conditions, or the best
    point found within ``max_evals`` evaluations (at least one).

    Returns:
        ``(t, f, g, evaluations)``; ``t = 0`` (with ``f0, g0``) when no trial beat the start.
    """
    gtd0 = float(g0 @ d)
    d_max = float(np.abs(d).max())
    point = lambda s: (s, *fun(x + s * d))
    prev = (0.0, f0, g0)
    cur = point(t)
    n = 1
    lo = hi = None
    while True:
        gtd = float(cur[2] @ d)
        if cur[1] > f0 + c1 * cur[0] * gtd0 or (n > 1 and cur[1] >= prev[1]):
            lo, hi = prev, cur
            break
        if abs(gtd) <= -c2 * gtd0:
            return (*cur, n)
        if gtd >= 0:
            lo, hi = cur, prev
            break
        if n >= max_evals:
            return (*cur, n) if cur[1] <= f0 else (0.0, f0, g0, n)
        # extrapolate: between a little beyond the step and ten times it
        s = _cubic_minimum(prev[0], prev[1], float(prev[2] @ d), cur[0], cur[1], gtd,
                           cur[0] + 0.01 * (cur[0] - prev[0]), 10.0 * cur[0])
        prev, cur = cur, point(s)
        n += 1
    # zoom: lo has the lower value and a slope pointing into the bracket
    while n < max_evals and abs(hi[0] - lo[0]) * d_max >= tolerance:
        left, right = min(lo[0], hi[0]), max(lo[0], hi[0])
        s = _cubic_minimum(lo[0], lo[1], float(lo[2] @ d), hi[0], hi[1], float(hi[2] @ d), left, right)
        margin = 0.1 * (right - left)  # keep off the ends, so the bracket shrinks
        s = min(max(s, left + margin), right - margin)
        cur = point(s)
        n += 1
        gtd = float(cur[2] @ d)
        if cur[1] > f0 + c1 * s * gtd0 or cur[1] >= lo[1]:
            hi = cur
            continue
        if abs(gtd) <= -c2 * gtd0:
            return (*cur, n)
        if gtd * (hi[0] - lo[0]) >= 0:
            hi = lo
        lo = cur
    return (*lo, n)


def minimize(fun: Objective, x0: np.ndarray, max_iter: int, tolerance_grad: float = 1e-5,
             tolerance_change: float = 1e-7, history: int = 100, max_eval: int | None = None) -> np.ndarray:
    """Minimise ``fun`` from ``x0 (n,)`` by L-BFGS: at most ``max_iter`` iterations and
    ``max_eval`` evaluations (default ``1.25 max_iter``); stops early where the gradient's
    largest entry is under ``tolerance_grad`` or a step or the change of ``f`` is under
    ``tolerance_change``. The first step is ``min(1, 1 / |g|_1)`` along ``-g``.

    Example:
        >>> import numpy as np
        >>> from motionprior.tracker.lbfgs import minimize
        >>> A = np.diag([1.0, 10.0]); b = np.array([1.0, -2.0])
        >>> x = minimize(lambda x: (0.5 * x @ A @ x - b @ x, A @ x - b), np.zeros(2), 20)
        >>> np.round(x, 4).tolist()
        [1.0, -0.2]
    """
    max_eval = max_iter * 5 // 4 if max_eval is None else int(max_eval)
    x = np.asarray(x0, dtype=np.float64).copy()
    f, g = fun(x)
    evals = 1
    if float(np.abs(g).max()) <= tolerance_grad:
        return x
    steps: list[np.ndarray] = []
    diffs: list[np.ndarray] = []
    rho: list[float] = []
    gamma = 1.0
    for it in range(max_iter):
        if it == 0:
            d, t = -g, min(1.0, 1.0 / float(np.abs(g).sum()))
        else:
            q = -g
            alpha = []
            for s, y, r in zip(reversed(steps), reversed(diffs), reversed(rho)):
                a = r * float(s @ q)
                q = q - a * y
                alpha.append(a)
            d = gamma * q
            for s, y, r, a in zip(steps, diffs, rho, reversed(alpha)):
                d = d + (a - r * float(y @ d)) * s
            t = 1.0
        gtd = float(g @ d)
        if gtd > -tolerance_change:
            break
        t, f_new, g_new, n = strong_wolfe(fun, x, f, g, d, t, max(1, max_eval - evals + 1))
        evals += n
        step, diff = t * d, g_new - g
        x = x + step
        f_prev, f, g = f, f_new, g_new
        ys = float(diff @ step)
        if ys > 1e-10:
            if len(steps) == history:
                steps.pop(0), diffs.pop(0), rho.pop(0)
            steps.append(step), diffs.append(diff), rho.append(1.0 / ys)
            gamma = ys / float(diff @ diff)
        if (evals >= max_eval or float(np.abs(g).max()) <= tolerance_grad
                or float(np.abs(step).max()) <= tolerance_change or abs(f - f_prev) < tolerance_change):
            break
    return x
