"""Bonded wheel–rail contact (TTB-2D's): the wheels follow the rail, and the contact force is
whatever keeps them there; the coupling enters every Newmark step as a small Schur system
(`kernels.integrate`)."""

from __future__ import annotations

import time

import numpy as np

from ..irregularity import Profile
from ..linalg.compliance import ColumnWindows
from ..model import Infrastructure
from ..settings import SolverSettings
from ..vehicle import GRAVITY_M_S2
from .crossing import RawResponse, Train, cached_operators, crossing_arrays, raw_response, use_correction
from .kernels import integrate
from .newmark import newmark_constants, scheme, time_grid


def simulate_bonded(infra: Infrastructure, train: Train, profile: Profile, settings: SolverSettings,
             record_dofs: np.ndarray, cache: dict | None = None) -> RawResponse:
    """Integrate one crossing with bonded wheel–rail contact (TTB-2D's); record the given
    infrastructure DOFs (natural numbering).

    ``cache``: a dict kept across crossings of this same ``infra`` (e.g. a campaign's bridge
    state): the factorised operators are stored there per time step and scheme and reused, so
    many crossings cost one factorisation (results are identical to separate runs)."""
    clock = time.perf_counter
    t_start = clock()
    t_s = time_grid(infra.layout.travel_m, train.speed_m_s, settings.max_frequency_hz, settings.dt_s,
                    settings.ttb2d_compat)
    nm = newmark_constants(*scheme(settings.newmark), t_s[1] - t_s[0])
    shared = cached_operators(infra, settings, t_s[1] - t_s[0], nm, cache)
    t_factor = clock()
    c = crossing_arrays(infra, train, profile, settings, t_s, shared)
    t_schur = clock()
    fac = shared.ops.fac
    z = shared.z if settings.interaction else ColumnWindows.empty(infra.n_dofs)
    nt, nw, nh = len(t_s), train.n_wheels, len(shared.h_k)
    rec = np.asarray(record_dofs, np.int64)
    out = outputs(nt, len(rec), train.n_dofs, nw, nh)
    u, q = c.u0.copy(), c.q0.copy()
    integrate(fac.step_rows, fac.step_cols, fac.inv_diag, shared.ops.m_band, shared.ops.c_band, nm,
              train.speed_m_s, GRAVITY_M_S2,
              c.dofs_p, c.wheels.N, c.wheels.dN, c.wheels.d2N, c.W, c.E,
              c.wheels.r_m, c.wheels.r_dot_m_s, c.wheels.r_ddot_m_s2,
              c.wheel_mass, c.kp, c.cp, c.wheel_map, c.loads, c.veh_mass, c.veh_damp, c.veh_ainv,
              c.veh_gravity, settings.interaction, c.s_inv, z.rows, z.lo, z.hi, z.index,
              use_correction(shared.z, nw),
              shared.h_dofs, shared.h_k, shared.h_c, shared.h_gap, shared.zh, shared.Ghh,
              c.closed0.copy(), c.H, u, q, fac.inverse_perm[rec], *out)
    t_end = clock()
    timings = {"factorize": t_factor - t_start, "setup": t_schur - t_factor,
               "integrate": t_end - t_schur}
    return raw_response(c, rec, out, settings, infra.n_dofs + train.n_dofs, fac.bandwidth, timings)


def outputs(nt: int, n_rec: int, nq: int, nw: int, nh: int) -> tuple:
    """Output arrays of the kernel: u, v, a (nt, n_rec); q, q̇, q̈ (nt, nq); z, ż, z̈, F (nt, nw);
    support force and state (nt, nh); active-set passes (nt,)."""
    return (*(np.empty((nt, n_rec)) for _ in range(3)), *(np.empty((nt, nq)) for _ in range(3)),
            *(np.empty((nt, nw)) for _ in range(4)), np.zeros((nt, nh)), np.zeros((nt, nh), bool),
            np.zeros(nt, np.int64))
