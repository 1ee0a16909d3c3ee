"""Banded Cholesky factor of a constant SPD matrix, in an ordering that keeps the band narrow.

The infrastructure's effective Newmark matrix is constant; it is factorised once here and solved
by the compiled kernel (`band_solve`) in O(n·kd) per right-hand side. Nodes sorted by position
along the track give kd = 6 for the standard track; reverse Cuthill–McKee is the fallback.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.linalg
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

UNROLLED = (6, 8)  # padded widths of the register-rotating solves


@dataclass(frozen=True, eq=False)
class BandedCholesky:
    """A = P·L·Lᵀ·Pᵀ with L banded; ``perm[k]`` is the original index of permuted DOF k.

    ``rows[j + K, k] = L[j, j−k]/L[j, j]`` and ``cols[j + K, k] = L[j+k, j]/L[j, j]`` for
    k = 1…K (zero padded), with K the smallest of UNROLLED ≥ kd (else kd); ``inv_diag[j] = 1/L[j, j]``.
    """

    perm: np.ndarray
    inverse_perm: np.ndarray
    bandwidth: int
    rows: np.ndarray
    cols: np.ndarray
    inv_diag: np.ndarray
    lapack_band: np.ndarray   # LAPACK lower band storage, for multi-RHS solves

    def solve_permuted(self, b: np.ndarray) -> np.ndarray:
        """Solve with right-hand sides already in permuted order, (n,) or (n, k)."""
        x, info = scipy.linalg.lapack.dpbtrs(self.lapack_band, b, lower=1)
        if info != 0:
            raise RuntimeError(f"dpbtrs failed with info={info}")
        return x

    def solve(self, b: np.ndarray) -> np.ndarray:
        """Solve A x = b in the original ordering."""
        return self.solve_permuted(b[self.perm])[self.inverse_perm]


def bandwidth(A: sp.spmatrix, perm: np.ndarray) -> int:
    Ap = sp.coo_matrix(A)
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    return int(np.abs(inv[Ap.row] - inv[Ap.col]).max()) if Ap.nnz else 0


def narrow_ordering(A: sp.spmatrix, position: np.ndarray | None = None) -> np.ndarray:
    """The narrower of: DOFs sorted by position along the track, and reverse Cuthill–McKee."""
    candidates = [reverse_cuthill_mckee(sp.csr_matrix(A), symmetric_mode=True).astype(np.int64)]
    if position is not None:
        candidates.append(np.lexsort((np.arange(len(position)), position)).astype(np.int64))
    return min(candidates, key=lambda p: bandwidth(A, p))


def factorize(A: sp.spmatrix, perm: np.ndarray | None = None) -> BandedCholesky:
    """Banded Cholesky of the SPD sparse matrix A in ordering ``perm`` (RCM if None)."""
    A = sp.csr_matrix(A)
    if perm is None:
        perm = narrow_ordering(A)
    n = A.shape[0]
    Ap = A[perm][:, perm].tocoo()
    low = Ap.row >= Ap.col
    kd = int((Ap.row - Ap.col)[low].max())
    ab = np.zeros((kd + 1, n))
    ab[(Ap.row - Ap.col)[low], Ap.col[low]] = Ap.data[low]
    c, info = scipy.linalg.lapack.dpbtrf(ab, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(
            f"matrix is not positive definite (leading minor {info}); the structure may be "
            "a mechanism (check the supports)")
    K = next((w for w in UNROLLED if kd <= w), kd)
    rows = np.zeros((n + K, K + 1))
    cols = np.zeros((n + K, K + 1))
    j = np.arange(n)
    inv_diag = 1.0 / c[0]
    for k in range(1, kd + 1):
        rows[j[k:] + K, k] = c[k, : n - k] * inv_diag[k:]      # L[j, j-k] / L[j, j]
        cols[j[: n - k] + K, k] = c[k, : n - k] * inv_diag[: n - k]  # L[j+k, j] / L[j, j]
    inverse = np.empty_like(perm)
    inverse[perm] = np.arange(n)
    return BandedCholesky(perm, inverse, kd, rows, cols, inv_diag, c)


@numba.njit(cache=True, fastmath=True)
def _solve_unrolled(rows, cols, inv_diag, b, work):
    # Forward L y = b then backward Lᵀ x = y, keeping the last 8 unknowns in registers; rows and
    # cols are pre-scaled by 1/L[j, j], so each unknown waits on its neighbour through one FMA.
    n = b.shape[0]
    K = rows.shape[1] - 1
    y1 = y2 = y3 = y4 = y5 = y6 = y7 = y8 = 0.0
    for j in range(n):
        r = rows[j + K]
        t = (r[8] * y8 + r[7] * y7) + (r[6] * y6 + r[5] * y5) + (r[4] * y4 + r[3] * y3) + r[2] * y2
        yj = (b[j] * inv_diag[j] - t) - r[1] * y1
        y8, y7, y6, y5, y4, y3, y2, y1 = y7, y6, y5, y4, y3, y2, y1, yj
        work[j] = yj
    y1 = y2 = y3 = y4 = y5 = y6 = y7 = y8 = 0.0
    for j in range(n - 1, -1, -1):
        c = cols[j + K]
        t = (c[8] * y8 + c[7] * y7) + (c[6] * y6 + c[5] * y5) + (c[4] * y4 + c[3] * y3) + c[2] * y2
        yj = (work[j] * inv_diag[j] - t) - c[1] * y1
        y8, y7, y6, y5, y4, y3, y2, y1 = y7, y6, y5, y4, y3, y2, y1, yj
        b[j] = yj


@numba.njit(cache=True)
def _solve_unrolled6(rows, cols, inv_diag, b, work):
    # As `_solve_unrolled` for bandwidths up to 6 (the standard track): two loads and FMAs fewer
    # per unknown.
    n = b.shape[0]
    K = rows.shape[1] - 1
    y1 = y2 = y3 = y4 = y5 = y6 = 0.0
    for j in range(n):
        r = rows[j + K]
        t = (r[6] * y6 + r[5] * y5) + (r[4] * y4 + r[3] * y3) + r[2] * y2
        yj = (b[j] * inv_diag[j] - t) - r[1] * y1
        y6, y5, y4, y3, y2, y1 = y5, y4, y3, y2, y1, yj
        work[j] = yj
    y1 = y2 = y3 = y4 = y5 = y6 = 0.0
    for j in range(n - 1, -1, -1):
        c = cols[j + K]
        t = (c[6] * y6 + c[5] * y5) + (c[4] * y4 + c[3] * y3) + c[2] * y2
        yj = (work[j] * inv_diag[j] - t) - c[1] * y1
        y6, y5, y4, y3, y2, y1 = y5, y4, y3, y2, y1, yj
        b[j] = yj


@numba.njit(cache=True, fastmath=True)
def _solve_generic(rows, cols, inv_diag, b, work):
    n = b.shape[0]
    K = rows.shape[1] - 1
    for j in range(n):
        s = b[j] * inv_diag[j]
        for k in range(1, min(K, j) + 1):
            s -= rows[j + K, k] * work[j - k]
        work[j] = s
    for j in range(n - 1, -1, -1):
        s = work[j] * inv_diag[j]
        for k in range(1, min(K, n - 1 - j) + 1):
            s -= cols[j + K, k] * b[j + k]
        b[j] = s


@numba.njit(cache=True)
def band_solve(rows, cols, inv_diag, b, work):
    """Solve L·Lᵀ x = b in place (permuted ordering); ``work`` is scratch of length n."""
    if rows.shape[1] - 1 == 6:
        _solve_unrolled6(rows, cols, inv_diag, b, work)
    elif rows.shape[1] - 1 == 8:
        _solve_unrolled(rows, cols, inv_diag, b, work)
    else:
        _solve_generic(rows, cols, inv_diag, b, work)



@numba.njit(cache=True, fastmath=True)
def band_solve_multi(rows, cols, inv_diag, B):
    """Solve L·Lᵀ X = B in place for B of shape (n, m); the m right-hand sides run side by side."""
    n, m = B.shape
    K = rows.shape[1] - 1
    for j in range(n):
        r = rows[j + K]
        bj = B[j]
        d = inv_diag[j]
        for c in range(m):
            bj[c] *= d
        for k in range(1, min(K, j) + 1):
            rk = r[k]
            bk = B[j - k]
            for c in range(m):
                bj[c] -= rk * bk[c]
    for j in range(n - 1, -1, -1):
        cl = cols[j + K]
        bj = B[j]
        d = inv_diag[j]
        for c in range(m):
            bj[c] *= d
        for k in range(1, min(K, n - 1 - j) + 1):
            ck = cl[k]
            bk = B[j + k]
            for c in range(m):
                bj[c] -= ck * bk[c]
