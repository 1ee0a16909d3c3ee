"""The TTB-2D way, kept as an independent check and as the benchmark baseline.

At every step the whole coupled system (vehicles + track + bridge) is assembled with the moving
wheel–rail terms of ttb2d_model.md §8.2 and factorised with a sparse LU. Same equations as the
fast solver, different linear algebra; orders of magnitude slower.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..irregularity import Profile
from ..model import Infrastructure
from ..vehicle import GRAVITY_M_S2, static_wheel_loads_N
from ..settings import SolverSettings
from .crossing import Train, static_state, wheel_kinematics
from .newmark import newmark_constants, scheme, time_grid


def simulate_reference(infra: Infrastructure, train: Train, profile: Profile,
                       settings: SolverSettings, steps: int | None = None) -> dict:
    """Bridge w (n_nodes, nt), vehicle q (nt, nq) and contact forces (nt, nw, TTB sign)."""
    lay = infra.layout
    t_s = time_grid(lay.travel_m, train.speed_m_s, settings.max_frequency_hz, settings.dt_s,
                    settings.ttb2d_compat)
    gamma, beta = scheme(settings.newmark)
    dt = t_s[1] - t_s[0]
    c = newmark_constants(gamma, beta, dt)
    _, wh = wheel_kinematics(infra, train, t_s, profile, settings.ttb2d_compat)
    if steps is not None:
        t_s = t_s[:steps]
    loads = -np.concatenate([static_wheel_loads_N(v) for v in train.vehicles])
    u0, q0, _ = static_state(infra, train, wh, settings, loads)
    n, nq = infra.n_dofs, train.n_dofs
    N = n + nq
    fixed = np.concatenate([infra.fixed, np.zeros(nq, bool)])
    M0 = sp.block_diag([infra.mass, train.block("mass")]).tocsr()
    C0 = sp.block_diag([infra.damping, train.block("damping")]).tocsr()
    K0 = sp.block_diag([infra.stiffness + sp.diags(infra.fixed.astype(float)),
                        train.block("stiffness")]).tocsr()
    f0 = np.concatenate([np.zeros(n), np.concatenate([v.gravity_load_N for v in train.vehicles])])
    B = train.wheel_map()
    m, kp, cp = (train.per_wheel(k) for k in ("wheelset_mass_kg", "primary_stiffness_N_m",
                                              "primary_damping_Ns_m"))
    v = train.speed_m_s
    x = np.concatenate([u0, q0])
    xd = np.zeros(N)
    xdd = np.zeros(N)
    nt = len(t_s)
    out_w = np.empty((infra.bridge.n_nodes, nt))
    out_q = np.empty((nt, nq))
    out_w[:, 0] = u0[infra.bridge.dof_w]
    out_q[0] = q0
    qcols = n + np.arange(nq)
    keep = sp.diags((~fixed).astype(float))
    for j in range(1, nt):
        f = f0.copy()
        d, N0, N1, N2 = wh.dofs[j], wh.N[j], wh.dN[j], wh.d2N[j]        # (nw, 4)
        if settings.interaction:
            # Triplets of the moving terms, summed on assembly (TTB-2D's "Faster" variant).
            o = lambda a, b: a[:, :, None] * b[:, None, :]               # noqa: E731
            dd = (np.repeat(d, 4, 1).ravel(), np.tile(d, (1, 4)).ravel())
            dq = (np.repeat(d, nq, 1).ravel(), np.tile(qcols, (len(kp), 4)).ravel())
            qd = (np.repeat(qcols[None, :], len(kp), 0).repeat(4, 1).ravel(), np.tile(d, (1, nq)).ravel())
            w = lambda a: a[:, None, None]                               # noqa: E731
            Mt = _sparse(N, [(dd, w(m) * o(N0, N0))])
            Ct = _sparse(N, [(dd, w(cp) * o(N0, N0) + w(2 * m * v) * o(N0, N1)),
                             (qd, -w(cp) * o(B, N0)), (dq, -w(cp) * o(N0, B))])
            Kt = _sparse(N, [(dd, w(kp) * o(N0, N0) + w(cp * v) * o(N0, N1) + w(m * v * v) * o(N0, N2)),
                             (qd, -w(kp) * o(B, N0) - w(cp * v) * o(B, N1)), (dq, -w(kp) * o(N0, B))])
            r, rd, rdd = wh.r_m[j], wh.r_dot_m_s[j], wh.r_ddot_m_s2[j]
            np.add.at(f, d, ((m * (GRAVITY_M_S2 - rdd) - (kp * r + cp * rd)))[:, None] * N0)
            f[qcols] += B.T @ (kp * r + cp * rd)
            M = M0 + keep @ Mt @ keep
            C = C0 + keep @ Ct @ keep
            K = K0 + keep @ Kt @ keep
        else:
            np.add.at(f, d, loads[:, None] * N0)
            M, C, K = M0, C0, K0
        f[fixed] = 0.0
        A_hat = c[0] * x + c[2] * xd + c[3] * xdd
        B_hat = c[1] * x - c[4] * xd - c[5] * xdd
        K_eff = (K + c[0] * M + c[1] * C).tocsc()
        x_new = spla.splu(K_eff).solve(f + M @ A_hat + C @ B_hat)
        xd = c[1] * x_new - B_hat
        xdd = c[0] * x_new - A_hat
        x = x_new
        out_w[:, j] = x[infra.bridge.dof_w]
        out_q[j] = x[n:]
    return {"t_s": t_s, "bridge_disp_m": out_w, "vehicle_disp": out_q}


def _sparse(n: int, parts) -> sp.csr_matrix:
    rows = np.concatenate([p[0][0] for p in parts])
    cols = np.concatenate([p[0][1] for p in parts])
    vals = np.concatenate([np.asarray(p[1]).ravel() for p in parts])
    return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
