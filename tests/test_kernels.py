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
