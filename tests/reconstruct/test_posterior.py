import pytest
import torch

from motionprior.errors import MotionPriorError
from motionprior.reconstruct.posterior import _UNTHREADED, cholesky_ex, gaussian_solve


def _spd(batch, n, seed=0):
    g = torch.Generator().manual_seed(seed)
    A = torch.randn(*batch, n, n, generator=g, dtype=torch.float64)
    return A @ A.transpose(-1, -2) / n + 0.1 * torch.eye(n, dtype=torch.float64)


@pytest.mark.parametrize("n", [_UNTHREADED, _UNTHREADED + 1, 150, 2 * _UNTHREADED + 3])
def test_block_cholesky_is_lapacks_factor(n):
    A = _spd((3, 2), n)
    L, info = cholesky_ex(A)
    ref, ref_info = torch.linalg.cholesky_ex(A)
    torch.testing.assert_close(L, ref, rtol=0, atol=1e-12)
    assert torch.equal(L, L.tril()) and torch.equal(info, ref_info)


def test_block_cholesky_reports_where_a_matrix_is_not_positive_definite():
    A = _spd((4,), 150)
    A[1, 100, 100] = -5.0  # fails in the trailing block
    A[2, 10, 10] = -5.0    # fails in the leading block
    _, info = cholesky_ex(A)
    _, ref = torch.linalg.cholesky_ex(A)
    assert info[0] == 0 and info[3] == 0 and info[1] > 75 and 0 < info[2] <= 75
    assert torch.equal(info != 0, ref != 0)
    with pytest.raises(MotionPriorError, match="not positive definite"):
        gaussian_solve(A, torch.ones(4, 150, dtype=torch.float64))


def test_gaussian_solve_solves_the_system():
    A = _spd((5,), 150, seed=1)
    h = torch.randn(5, 150, dtype=torch.float64, generator=torch.Generator().manual_seed(2))
    L, c, hc = gaussian_solve(A, h)
    torch.testing.assert_close(A @ c[..., None], h[..., None], rtol=0, atol=1e-9)
    torch.testing.assert_close(hc, (h * c).sum(-1))
    torch.testing.assert_close(L @ L.transpose(-1, -2), A)
