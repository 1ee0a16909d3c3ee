"""Bridge fields from nodal histories: bending moment, shear, quasi-static response, sections.

Bending moment M = EI·w'' (sagging positive) and shear V = EI·w''' from each element's end
values, averaged at interior nodes (TTB-2D BM/Shear_calc_mode = 1).
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

from .fe.beam import Beam
from .fe.elements import hermite
from .model import Infrastructure
from .solver.banded import factorize, narrow_ordering
from .solver.kernels import compliance_rows


@numba.njit(cache=True)
def _moment_and_shear(a, EI_ends, w, theta, moment, shear):
    # w, theta, moment, shear: (nt, n_nodes), contiguous along the beam.
    nt, n_el = w.shape[0], a.shape[0]
    wl = np.full(n_el, 0.5)                       # nodal averaging of the two element end values
    wr = np.full(n_el, 0.5)
    wl[0] = 1.0
    wr[-1] = 1.0
    for t in range(nt):
        for i in range(n_el + 1):
            moment[t, i] = 0.0
            shear[t, i] = 0.0
        for e in range(n_el):
            dw = w[t, e + 1] - w[t, e]
            t1 = theta[t, e]
            t2 = theta[t, e + 1]
            c0 = 6 * dw / a[e] ** 2 - (4 * t1 + 2 * t2) / a[e]     # w''(0)
            c1 = -6 * dw / a[e] ** 2 + (2 * t1 + 4 * t2) / a[e]    # w''(a)
            el, er = EI_ends[e, 0], EI_ends[e, 1]
            moment[t, e] += wl[e] * el * c0
            moment[t, e + 1] += wr[e] * er * c1
            v = (0.5 * (el + er) * (c1 - c0) + (er - el) * 0.5 * (c0 + c1)) / a[e]
            shear[t, e] += wl[e] * v
            shear[t, e + 1] += wr[e] * v


def moment_and_shear(beam: Beam, w: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nodal bending moment [N m] and shear [N] from nodal w, θ histories (n_nodes, nt).

    Per element of length a, with Δw = w₂ − w₁: w''(0) = 6Δw/a² − (4θ₁ + 2θ₂)/a and
    w''(a) = −6Δw/a² + (2θ₁ + 4θ₂)/a; M = EI·w'' at each end and V = d(EI·w'')/dx (= EI·w'''
    for constant EI). Interior nodes take the mean of their two elements. Returned as
    (n_nodes, nt) views of step-major arrays.
    """
    wt, tt = np.ascontiguousarray(w.T), np.ascontiguousarray(theta.T)
    moment = np.empty(wt.shape)
    shear = np.empty(wt.shape)
    _moment_and_shear(beam.element_length_m, beam.EI_ends_Nm2, wt, tt, moment, shear)
    return moment.T, shear.T


def quasi_static_bridge(infra: Infrastructure, dofs: np.ndarray, N: np.ndarray,
                        loads_N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bridge w, θ (n_nodes, nt) of the track + bridge under the static axle loads at each step.

    K·U_st(t) = Σ_i P_i·N_i(t) with the infrastructure stiffness only (TTB-2D §10.3), through
    the influence rows K⁻¹[bridge DOFs, :] from one factorisation. ``loads_N`` negative = down.
    """
    K = infra.stiffness + sp.diags(infra.fixed.astype(float))
    fac = factorize(K, narrow_ordering(K, infra.dof_x_m))
    bridge_dofs = np.concatenate([infra.bridge.dof_w, infra.bridge.dof_theta])
    rows = compliance_rows(fac.rows, fac.cols, fac.inv_diag, fac.inverse_perm[bridge_dofs])
    influence = rows[:, fac.inverse_perm]                   # (n_bridge_dofs, n) natural order
    nt = dofs.shape[0]
    steps = np.broadcast_to(np.arange(nt)[:, None, None], dofs.shape)
    load = sp.csr_matrix(((N * loads_N[None, :, None]).ravel(), (steps.ravel(), dofs.ravel())),
                         shape=(nt, infra.n_dofs))
    out = (load @ influence.T).T                            # (n_bridge_dofs, nt) view
    nb = infra.bridge.n_nodes
    return out[:nb], out[nb:]


def hermite_at(beam: Beam, x_m: float, w: np.ndarray, theta: np.ndarray,
               derivative: int = 0) -> np.ndarray:
    """FE (Hermite) interpolation at track position x of a nodal field given as w, θ (n_nodes, nt),
    or of its x-derivative."""
    elem, xi, _ = beam.locate(np.array([x_m]))
    e = int(elem[0])
    N = hermite(xi, beam.element_length_m[elem], derivative)[0]
    return N[0] * w[e] + N[1] * theta[e] + N[2] * w[e + 1] + N[3] * theta[e + 1]


def linear_at(node_x: np.ndarray, x_m: float, field: np.ndarray) -> np.ndarray:
    """Linear interpolation between nodes of a nodal field (n_nodes, nt) at x (TTB-2D B58)."""
    j = int(np.clip(np.searchsorted(node_x, x_m, side="right") - 1, 0, len(node_x) - 2))
    f = (x_m - node_x[j]) / (node_x[j + 1] - node_x[j])
    return (1 - f) * field[j] + f * field[j + 1]
