import numpy as np
import torch

from motionprior.tracker.lbfgs import minimize, strong_wolfe


def _rosenbrock(x):
    f = 100.0 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2
    g = np.array([-400.0 * x[0] * (x[1] - x[0] ** 2) - 2 * (1 - x[0]), 200.0 * (x[1] - x[0] ** 2)])
    return f, g


def test_minimize_finds_the_rosenbrock_minimum():
    x = minimize(_rosenbrock, np.array([-1.2, 1.0]), max_iter=200, tolerance_grad=1e-9, tolerance_change=1e-14,
                 max_eval=400)
    np.testing.assert_allclose(x, [1.0, 1.0], atol=1e-5)


def test_minimize_matches_torch_lbfgs_on_a_quadratic():
    rng = np.random.default_rng(0)
    M = rng.normal(size=(34, 34))
    A, b = M @ M.T / 34 + np.eye(34), rng.normal(size=34)
    fun = lambda x: (0.5 * x @ A @ x - b @ x, A @ x - b)
    ours = minimize(fun, np.zeros(34), max_iter=100, tolerance_grad=1e-10, tolerance_change=1e-14, max_eval=200)
    z = torch.zeros(34, dtype=torch.float64, requires_grad=True)
    At, bt = torch.as_tensor(A), torch.as_tensor(b)
    opt = torch.optim.LBFGS([z], max_iter=100, line_search_fn="strong_wolfe", tolerance_grad=1e-10,
                            tolerance_change=1e-14)

    def closure():
        opt.zero_grad()
        e = 0.5 * z @ At @ z - bt @ z
        e.backward()
        return e

    opt.step(closure)
    exact = np.linalg.solve(A, b)
    np.testing.assert_allclose(ours, exact, atol=1e-6)
    np.testing.assert_allclose(ours, z.detach().numpy(), atol=1e-6)


def test_minimize_respects_the_evaluation_budget():
    def count(max_eval):
        calls = []

        def fun(x):
            calls.append(1)
            return _rosenbrock(x)

        minimize(fun, np.array([-1.2, 1.0]), max_iter=50, max_eval=max_eval)
        return len(calls)

    assert count(1000) > 11  # the run needs more than the budget below
    assert count(10) <= 11   # the budget, plus at most the last line search's first trial


def test_strong_wolfe_step_meets_both_conditions():
    x = np.array([-1.2, 1.0])
    f0, g0 = _rosenbrock(x)
    d = -g0
    t, f, g, n = strong_wolfe(_rosenbrock, x, f0, g0, d, 1.0 / np.abs(g0).sum(), max_evals=25)
    assert t > 0 and n >= 1
    assert f <= f0 + 1e-4 * t * (g0 @ d)
    assert abs(g @ d) <= 0.9 * abs(g0 @ d)
    np.testing.assert_allclose((f, *g), (_rosenbrock(x + t * d)[0], *_rosenbrock(x + t * d)[1]))


def test_minimize_does_not_step_into_a_nan_objective():
    # finite at the start, NaN everywhere else: the line search finds no better point, so x0 stays
    x0 = np.array([0.5, -0.25])
    fun = lambda x: (1.0, np.ones(2)) if np.array_equal(x, x0) else (float("nan"), np.full(2, np.nan))
    np.testing.assert_array_equal(minimize(fun, x0, max_iter=10), x0)
