"""Scatter element and spring kernels into global sparse matrices."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class Triplets:
    """Accumulates (row, col, value) entries; duplicates are summed on conversion."""

    def __init__(self, n: int):
        self.n = n
        self._rows: list[np.ndarray] = []
        self._cols: list[np.ndarray] = []
        self._vals: list[np.ndarray] = []

    def add_blocks(self, dofs: np.ndarray, blocks: np.ndarray) -> None:
        """Add element blocks (n_el, k, k) at DOFs (n_el, k)."""
        k = dofs.shape[1]
        self._rows.append(np.repeat(dofs, k, axis=1).ravel())
        self._cols.append(np.tile(dofs, (1, k)).ravel())
        self._vals.append(np.asarray(blocks, float).ravel())

    def add_springs(self, i: np.ndarray, j: np.ndarray, value: np.ndarray | float) -> None:
        """Two-node springs between DOFs i and j: +v on (i,i), (j,j) and −v on (i,j), (j,i)."""
        i, j = np.atleast_1d(i), np.atleast_1d(j)
        v = np.broadcast_to(np.asarray(value, float), i.shape)
        self._rows += [i, j, i, j]
        self._cols += [i, j, j, i]
        self._vals += [v, v, -v, -v]

    def add_diagonal(self, i: np.ndarray, value: np.ndarray | float) -> None:
        """Grounded springs or lumped masses on DOFs i."""
        i = np.atleast_1d(i)
        self._rows.append(i)
        self._cols.append(i)
        self._vals.append(np.broadcast_to(np.asarray(value, float), i.shape))

    def tocsr(self) -> sp.csr_matrix:
        if not self._rows:
            return sp.csr_matrix((self.n, self.n))
        rows, cols, vals = (np.concatenate(a) for a in (self._rows, self._cols, self._vals))
        return sp.coo_matrix((vals, (rows, cols)), shape=(self.n, self.n)).tocsr()


def rayleigh_coefficients(damping_ratio: float, omega_a: float, omega_b: float) -> tuple[float, float]:
    """(α, β) of C = αM + βK with ratio ξ at ω_a and ω_b: α = 2ξω_aω_b/(ω_a+ω_b), β = 2ξ/(ω_a+ω_b)."""
    s = omega_a + omega_b
    return 2 * damping_ratio * omega_a * omega_b / s, 2 * damping_ratio / s


def constrain(matrix: sp.spmatrix, fixed: np.ndarray) -> sp.csr_matrix:
    """Zero the rows and columns of fixed DOFs (boolean mask)."""
    keep = sp.diags((~fixed).astype(float))
    return (keep @ matrix @ keep).tocsr()
