"""Columns of A₀⁻¹ at the running-beam DOFs, with the window of rows where each matters.

The effective Newmark matrix A₀ = K + M/(βΔt²) + γC/(βΔt) is dominated by its mass term, so a
unit load on the rail moves only part of the model: a few metres of track off the bridge, the
bridge and the track on it. Each column's window is the contiguous range of rows (banded
ordering) outside which every entry is below ``tol`` (default ε = 2⁻⁵², the rounding level of
the solve) times its largest; the per-step correction y −= Σ sᵢ·A₀⁻¹Nᵢ runs over the union of
the windows of a wheel's four DOFs only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .banded import band_solve_multi


WINDOW_TOLERANCE = float(np.finfo(float).eps)


@dataclass(frozen=True, eq=False)
class ColumnWindows:
    """A₀⁻¹ columns stored as rows (n_cols, n) in permuted order; column c matters in rows
    ``lo[c] … hi[c] − 1``; ``index[dof]`` is the column of a permuted DOF (−1: not stored)."""

    rows: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    index: np.ndarray

    @classmethod
    def empty(cls, n: int) -> ColumnWindows:
        """No stored columns (moving forces, or a second solve instead of the correction)."""
        z = np.zeros(1, np.int64)
        return cls(np.zeros((1, 1)), z, z, np.full(n, -1, np.int64))

    @property
    def mean_length(self) -> float:
        return float((self.hi - self.lo).mean()) if len(self.lo) else 0.0


def compliance_rows(rows, cols, inv_diag, dofs, chunk: int = 64) -> np.ndarray:
    """Columns of A⁻¹ at the given permuted DOFs, returned as rows (len(dofs), n)."""
    n = inv_diag.shape[0]
    out = np.empty((len(dofs), n))
    for start in range(0, len(dofs), chunk):
        idx = dofs[start:start + chunk]
        B = np.zeros((n, len(idx)))
        B[idx, np.arange(len(idx))] = 1.0
        band_solve_multi(rows, cols, inv_diag, B)
        out[start:start + len(idx)] = B.T
    return out


def column_windows(rows, cols, inv_diag, dofs: np.ndarray, tol: float = WINDOW_TOLERANCE,
                   chunk: int = 64) -> ColumnWindows:
    """A₀⁻¹ columns at the permuted ``dofs`` (from the banded factor) and their windows."""
    out = compliance_rows(rows, cols, inv_diag, dofs, chunk)
    n = out.shape[1]
    lo = np.empty(len(dofs), np.int64)
    hi = np.empty(len(dofs), np.int64)
    for first in range(0, len(dofs), chunk):                  # in blocks: no n_cols × n temporaries
        mag = np.abs(out[first:first + chunk])
        keep = mag > tol * mag.max(axis=1, keepdims=True)
        lo[first:first + chunk] = np.argmax(keep, axis=1)
        hi[first:first + chunk] = n - np.argmax(keep[:, ::-1], axis=1)
    index = np.full(n, -1, np.int64)
    index[dofs] = np.arange(len(dofs))
    return ColumnWindows(out, lo, hi, index)


@numba.njit(cache=True, inline="always")
def element_span(d):
    """(first, last) of an element's permuted DOFs d (4)."""
    return min(min(d[0], d[1]), min(d[2], d[3])), max(max(d[0], d[1]), max(d[2], d[3]))


@numba.njit(cache=True, inline="always")
def outside(z_lo, z_hi, c, span):
    """Whether an element (its `element_span`) lies outside column c's window: its entries there
    are taken as zero and its memory is not touched (wheels far apart)."""
    return span[1] < z_lo[c] or span[0] >= z_hi[c]


@numba.njit(cache=True)
def subtract_columns4(y, coef, z_rows, z_lo, z_hi, c):
    """y −= Σ_b coef[b]·(column c[b]) for the four DOFs of an element, over their windows."""
    lo = min(min(z_lo[c[0]], z_lo[c[1]]), min(z_lo[c[2]], z_lo[c[3]]))
    hi = max(max(z_hi[c[0]], z_hi[c[1]]), max(z_hi[c[2]], z_hi[c[3]]))
    c0, c1, c2, c3 = coef[0], coef[1], coef[2], coef[3]
    yv = y[lo:hi]                       # views: a loop from 0 vectorises, one from lo does not
    r0, r1, r2, r3 = z_rows[c[0], lo:hi], z_rows[c[1], lo:hi], z_rows[c[2], lo:hi], z_rows[c[3], lo:hi]
    for j in range(yv.shape[0]):
        yv[j] -= (c0 * r0[j] + c1 * r1[j]) + (c2 * r2[j] + c3 * r3[j])
