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
from .crossing import (RawResponse, Train, cached_operators, crossing_arrays, kernel_operators,
                       kernel_supports, raw_response, use_correction)
from .kernels import Coupling, Recording, WheelPath, compliance, integrate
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
    wh = c.wheels
    path = WheelPath(c.dofs_p, wh.N, wh.dN, wh.d2N, c.W, c.E, wh.r_m, wh.r_dot_m_s, wh.r_ddot_m_s2)
    coupling = Coupling(
        wheel_mass=c.wheel_mass, kp=c.kp, cp=c.cp, static_load=c.loads, wheel_map=c.wheel_map,
        mass=c.veh_mass, damp=c.veh_damp, ainv=c.veh_ainv, gravity_load=c.veh_gravity, H=c.H,
        s_inv=c.s_inv, speed=float(train.speed_m_s), gravity=GRAVITY_M_S2,
        coupled=bool(settings.interaction))
    integrate(kernel_operators(shared, nm), path, coupling, compliance(z, use_correction(shared.z, nw)),
              kernel_supports(shared), c.closed0.copy(), u, q, Recording(fac.inverse_perm[rec], *out))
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
