"""Small compiled helpers of the time-stepping kernels against numpy."""

from __future__ import annotations

import numpy as np
import pytest

from ttbsense.solver.kernels import _invert


@pytest.mark.parametrize("m", [1, 4, 32])
def test_invert_equals_numpy_inverse_with_pivoting(m):
    rng = np.random.default_rng(m)
    A = rng.normal(size=(m, m)) + m * np.eye(m)
    A = A[rng.permutation(m)]                       # needs row exchanges
    if m > 1:
        A[0, 0] = 0.0                               # a zero leading pivot
    expected = np.linalg.inv(A)
    got = A.copy()
    _invert(got, np.zeros((m, 2 * m)))
    assert np.abs(got - expected).max() <= 1e-12 * np.abs(expected).max()


@pytest.mark.parametrize("n, kd", [(40, 6), (41, 6), (41, 3), (40, 8), (30, 11)])
def test_band_solve_equals_a_dense_solve(n, kd):
    """The per-step banded solve (two-ahead sweeps for kd ≤ 6, register-rotating for 8,
    generic beyond), odd and even sizes, against numpy on the dense matrix."""
    import scipy.sparse as sp

    from ttbsense.solver.banded import band_solve, factorize

    rng = np.random.default_rng(n + kd)
    B = sp.random(n, n, density=0.5, random_state=rng, format="csr")
    B = B.multiply(np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= kd)
    A = (B @ B.T + n * sp.eye(n)).tocsr()
    A = A.multiply(np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= kd).tocsr()
    A = A + 2 * n * sp.eye(n)
    fac = factorize(A, np.arange(n))
    assert fac.bandwidth == kd
    b = rng.normal(size=n)
    x = b.copy()
    band_solve(fac.step_rows, fac.step_cols, fac.inv_diag, x, np.zeros(n))
    expected = np.linalg.solve(A.toarray(), b)
    assert np.abs(x - expected).max() <= 1e-13 * np.abs(expected).max()
