import math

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
