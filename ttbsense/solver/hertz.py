"""Wheel–rail contact that can separate: Hertzian springs F = C_H·⟨δ⟩₊^{3/2}.

The wheels become DOFs of their vehicles (mass m_w, primary spring to the bogie); the rail and
wheel meet through a nonlinear spring with compression δ = N·u + r − z (rail surface plus
irregularity above the wheel's bottom). Per Newmark step the infrastructure is still solved once
with its constant factor; u and the wheel DOFs are affine in the contact forces F, so
δ = δ₀ − C·F with C = NᵀA₀⁻¹N + (A_v⁻¹)_wheels, and F = C_H⟨δ₀ − C·F⟩₊^{3/2} is solved by
Newton on the nw contact forces. Separation (δ ≤ 0) gives F = 0 exactly. Hanging sleepers
(unilateral supports with a gap) are an active set around that Newton: for a given set the
support forces are affine in F and drop out into δ₀ and C (`_contact_with_supports`).
"""

from __future__ import annotations

import logging
import math
import time
from typing import NamedTuple

import numba
import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

from ..linalg.banded import band_solve
from ..linalg.compliance import element_span, outside
from ..model import static_stiffness
from ..vehicle import GRAVITY_M_S2, static_wheel_loads_N
from .crossing import (RawResponse, cached_operators, check_divergence, kernel_operators,
                       kernel_supports, touching_at_rest, unilateral_supports, use_correction,
                       wheel_kinematics, with_supports)
from .kernels import (ACTIVE_SET_MAX_ITERATIONS, Recording, WheelPath, advance, advance_vehicle,
                      compliance, dot4, matvec, predict, record_state, record_supports, resolve,
                      step_arrays, support_loads, support_update, z_correct)
from .newmark import newmark_constants, scheme, time_grid

log = logging.getLogger(__name__)

NEWTON_MAX_ITERATIONS = 40


class HertzContact(NamedTuple):
    """The Hertzian kernel's vehicles with their wheels as DOFs (`wheel_vehicle_matrices`):
    C_H per axle [N/m^1.5], the wheels' DOF indices, M, C, A_v⁻¹ and gravity loads, the wheel
    block of A_v⁻¹ (nw, nw), G = NᵀA₀⁻¹N (nt, nw, nw) and the local rail compliance (nt, nw)."""

    CH: np.ndarray
    wheel_index: np.ndarray
    mass: np.ndarray
    damp: np.ndarray
    ainv: np.ndarray
    gravity_load: np.ndarray
    Cveh: np.ndarray
    G_nn: np.ndarray
    c_local: np.ndarray


WHEELS_PER_AXLE = 2      # one 2D "wheel" is an axle: two wheels on the two rails


def zhai_chen_coefficient(wheel_radius_m: float) -> float:
    """One wheel's C_H = G^(−3/2) with G = 4.57·R^(−0.149)·10⁻⁸ m/N^(2/3) (conical profile)
    [N/m^1.5]."""
    G = 4.57e-8 * wheel_radius_m ** -0.149
    return G ** -1.5


def axle_hertz_coefficient(settings) -> float:
    """C_H of the 2D model's contact, one axle: 2·C_H of one wheel [N/m^1.5].

    The 2D wheel DOF is a wheelset on both rails, and the one rail beam is both rails, so the
    two wheels share one compression δ; each carries C_H·δ^{3/2}, so the axle load is
    F = 2·C_H·δ^{3/2}: δ = (F/2/C_H)^{2/3} = ((P/2)/C_H)^{2/3} (each wheel under half the axle
    load) and the linearised stiffness dF/dδ = (3/2)·(2C_H)^{2/3}·F^{1/3}. ``settings``'
    ``hertz_coefficient_N_m1_5`` (or the Zhai/Chen formula from ``wheel_radius_m``) is one
    wheel's coefficient.
    """
    per_wheel = settings.hertz_coefficient_N_m1_5 or zhai_chen_coefficient(settings.wheel_radius_m)
    return WHEELS_PER_AXLE * per_wheel


def wheel_vehicle_matrices(train):
    """(M, C, K, f, wheel index (nw,)) of the vehicles with their wheels as DOFs.

    DOFs: every vehicle's own DOFs, then its wheels; the primary spring of wheel i joins b_i·q
    to z_i: K = [[K_v, −k_p Bᵀ], [−k_p B, k_p]] (C alike); wheel gravity m_w·g.
    """
    blocks = []
    wheel_index = []
    offset = 0
    for veh in train.vehicles:
        n, nw = veh.n_dofs, veh.n_wheels
        B, kp, cp, mw = veh.wheel_map, veh.primary_stiffness_N_m, veh.primary_damping_Ns_m, veh.wheelset_mass_kg
        K = np.block([[veh.stiffness, -(B.T * kp)], [-(kp[:, None] * B), np.diag(kp)]])
        C = np.block([[veh.damping, -(B.T * cp)], [-(cp[:, None] * B), np.diag(cp)]])
        M = scipy.linalg.block_diag(veh.mass, np.diag(mw))
        f = np.concatenate([veh.gravity_load_N, mw * GRAVITY_M_S2])
        blocks.append((M, C, K, f))
        wheel_index += list(offset + n + np.arange(nw))
        offset += n + nw
    M = scipy.linalg.block_diag(*(b[0] for b in blocks))
    C = scipy.linalg.block_diag(*(b[1] for b in blocks))
    K = scipy.linalg.block_diag(*(b[2] for b in blocks))
    f = np.concatenate([b[3] for b in blocks])
    return M, C, K, f, np.asarray(wheel_index, np.int64)


@numba.njit(cache=True)
def point_compliance(z_rows, z_lo, z_hi, z_index, dofs, N):
    """G(t) = NᵀA₀⁻¹N (nt, nw, nw): rail deflection at wheel i per unit load at wheel j.

    Formed directly: as S − I from the Schur matrices it would lose the ~9 digits by which
    1 exceeds these ~1e-9 m/N entries, and the contact forces would carry 1e-7 relative errors.
    """
    nt, nw, _ = N.shape
    G = np.zeros((nt, nw, nw))
    for n in range(nt):
        for i in range(nw):
            for j in range(nw):
                d = dofs[n, j]
                span = element_span(d)
                acc = 0.0
                for a in range(4):
                    c = z_index[dofs[n, i, a]]
                    if outside(z_lo, z_hi, c, span):
                        continue
                    row = z_rows[c]
                    za = 0.0
                    for b in range(4):
                        za += row[d[b]] * N[n, j, b]
                    acc += N[n, i, a] * za
                G[n, i, j] = acc
    return G


@numba.njit(cache=True)
def _contact_forces(delta0, Cmat, CH, F):
    """Newton on F = C_H⟨δ₀ − C·F⟩₊^{3/2}, from the current F; returns the iterations."""
    nw = F.shape[0]
    for it in range(1, NEWTON_MAX_ITERATIONS + 1):
        d = delta0 - Cmat @ F
        R = np.empty(nw)
        J = np.eye(nw)
        scale = 0.0
        for i in range(nw):
            di = d[i] if d[i] > 0.0 else 0.0
            R[i] = F[i] - CH[i] * di ** 1.5
            scale = max(scale, abs(F[i]), CH[i] * di ** 1.5)
            g = 1.5 * CH[i] * math.sqrt(di)
            for j in range(nw):
                J[i, j] += g * Cmat[i, j]
        step = np.linalg.solve(J, R)
        F -= step
        for i in range(nw):
            if F[i] < 0.0:
                F[i] = 0.0
        if np.abs(step).max() <= 1e-10 * (scale + 1.0):
            return it
    return NEWTON_MAX_ITERATIONS + 1


@numba.njit(cache=True)
def _contact_with_supports(step, y, Bh, path, a1, delta0, Cmat, CH, F, sup, closed, unknowns):
    """Contact forces F and hanging-support forces of one step: an active set on the supports
    around the Newton on F.

    For a fixed set the support unknowns t = κ_h·hᵀu (κ_h = k + γc/(βΔt) where closed, else 0)
    are linear in F: t = t₀ − X·F with (I + κ_h G_hh)·[t₀, X] = κ_h·[hᵀŷ + G_hh β, G_hnᵀ]
    (β = c·hᵀB̂ − k·g where closed: the load of a closed support, G_hn = hᵀA₀⁻¹N). Eliminating t
    leaves the same contact problem with δ₀' = δ₀ + G_nh(β − t₀) and C' = C − G_nh·X. Then the
    set follows the contact law p > 0 ∧ k·p + c·ṗ > 0 (p = −(hᵀu + g)) until it no longer
    changes, as in the bonded kernel (`kernels.support_update`). ``unknowns``: (t, β), filled
    here. Returns (Newton iterations summed over passes, passes).
    """
    dofs, N0 = path.dofs, path.N0
    h_dofs, h_k, h_c, h_gap, zh, Ghh = sup.dofs, sup.k, sup.c, sup.gap, sup.zh, sup.Ghh
    t, beta = unknowns
    nw = F.shape[0]
    nh = h_dofs.shape[0]
    eh = np.zeros(nh)
    hB = np.zeros(nh)
    Gnh = np.zeros((nw, nh))
    for k in range(nh):
        eh[k] = y[h_dofs[k, 0]] - y[h_dofs[k, 1]]
        hB[k] = Bh[h_dofs[k, 0]] - Bh[h_dofs[k, 1]]
        for i in range(nw):
            Gnh[i, k] = dot4(N0[step, i], zh[k], dofs[step, i])
    kappa = np.zeros(nh)
    rhs = np.zeros((nh, nw + 1))
    iterations = 0
    flips = np.zeros(nh, np.int64)
    passes = 0
    for passes in range(1, ACTIVE_SET_MAX_ITERATIONS + 2):
        support_loads(closed, hB, h_k, h_c, h_gap, a1, beta, kappa)
        ehp = eh + Ghh @ beta
        A = np.eye(nh) + kappa[:, None] * Ghh
        for k in range(nh):
            rhs[k, 0] = kappa[k] * ehp[k]
            for i in range(nw):
                rhs[k, i + 1] = kappa[k] * Gnh[i, k]
        sol = np.linalg.solve(A, rhs)
        t0 = np.ascontiguousarray(sol[:, 0])
        X = np.ascontiguousarray(sol[:, 1:])
        d0 = delta0 + Gnh @ (beta - t0)
        C2 = Cmat - Gnh @ X
        iterations += _contact_forces(d0, C2, CH, F)
        t[:] = t0 - X @ F
        hTu = ehp - Ghh @ t - Gnh.T @ F
        if not support_update(hTu, hB, h_k, h_c, h_gap, a1, closed, flips):
            return iterations, passes
    return iterations, passes


@numba.njit(cache=True)
def integrate_hertz(ops, path, contact, z, sup, closed, u, q, F, rec):
    """Newmark stepping with Hertzian contact (ops: `kernels.Operators`; path:
    `kernels.WheelPath`; contact: `HertzContact`; z: `kernels.Compliance`; sup:
    `kernels.Supports` with their state ``closed``; rec: `kernels.Recording`, its ``passes``
    the Newton iterations); q holds vehicle and wheel DOFs, F the contact forces. Returns the
    number of steps whose support active set hit its cap."""
    rows, cols, inv_diag, m_band, nm = ops.rows, ops.cols, ops.inv_diag, ops.m_band, ops.nm
    dofs, N0, r = path.dofs, path.N0, path.r
    CH, wheel_index, veh_ainv = contact.CH, contact.wheel_index, contact.ainv
    Cveh, G_nn, c_local = contact.Cveh, contact.G_nn, contact.c_local
    use_z, zh, h_dofs = z.use, sup.zh, sup.dofs
    out_z, out_zd, out_zdd, out_force, out_iterations = rec.z, rec.zd, rec.zdd, rec.force, rec.passes
    nt, nw, _ = dofs.shape
    n = u.shape[0]
    nh = h_dofs.shape[0]
    a0, a1 = nm[0], nm[1]
    (qd, qdd, Ah_pad, Bh_pad, Ah, Bh, rhs, y, work, Aq, Bq, fq, tmp, zq, t,
     beta) = step_arrays(u, q.shape[0], nh, m_band.shape[0] - 1)
    for i in range(n):                          # at rest: u̇ = ü = 0
        Ah[i] = a0 * u[i]
        Bh[i] = a1 * u[i]
    delta0 = np.zeros(nw)
    Cmat = np.zeros((nw, nw))
    capped = 0
    for step in range(nt):
        if step > 0:
            predict(ops, Ah_pad, Bh_pad, rhs, q, qd, qdd, Aq, Bq, contact, fq, tmp)
            if use_z:
                y = rhs                 # solved in place: rhs is not needed again this step
            else:
                y[:] = rhs
            band_solve(rows, cols, inv_diag, y, work)
            matvec(veh_ainv, fq, zq)
            for i in range(nw):
                delta0[i] = dot4(N0[step, i], y, dofs[step, i]) + r[step, i] - zq[wheel_index[i]]
                for j in range(nw):
                    Cmat[i, j] = G_nn[step, i, j] + Cveh[i, j]
                Cmat[i, i] += c_local[step, i]
            if nh == 0:
                out_iterations[step] = _contact_forces(delta0, Cmat, CH, F)
            else:
                its, passes = _contact_with_supports(step, y, Bh, path, nm[1], delta0, Cmat, CH, F,
                                                     sup, closed, (t, beta))
                out_iterations[step] = its
                if passes > ACTIVE_SET_MAX_ITERATIONS:
                    capped += 1
            if use_z:
                z_correct(step, y, F, t, beta, dofs, N0, z, zh, True)
            else:
                resolve(step, rhs, y, work, ops, F, t, beta, dofs, N0, h_dofs, True)
            for i in range(nw):
                fq[wheel_index[i]] += F[i]
            matvec(veh_ainv, fq, tmp)
            advance_vehicle(nm, tmp, q, qd, qdd, Aq, Bq)
        record_state(step, y, Ah, Bh, a0, a1, q, qd, qdd, rec)
        for i in range(nw):
            w = wheel_index[i]
            out_z[step, i] = q[w]
            out_zd[step, i] = qd[w]
            out_zdd[step, i] = qdd[w]
            out_force[step, i] = -F[i]          # TTB-2D sign: negative = compression
        record_supports(step, y, Ah, Bh, a0, a1, sup, closed, rec)
        advance(nm, y, Ah, Bh)
    return capped


def local_compliance(infra, wheels) -> np.ndarray:
    """Deflection per unit load under a point load inside a rail element, beyond the Hermite
    interpolation of the nodal solution: ξ³(a − ξ)³/(3·EI·a³) (the element clamped at its nodes).

    The FE nodal values are exact, but N·u misses this in-element part; without it the contact
    point rises and falls once per element and puts an element-passing line into the wheel
    acceleration. Zero off the beam and in elements touching a fixed DOF.
    """
    beam = infra.running
    elem, xi, inside = beam.locate(wheels.x_m)
    a = beam.element_length_m[elem]
    EI = beam.EI_ends_Nm2[elem].mean(axis=-1)
    free = ~infra.fixed[beam.element_dofs[elem]].any(axis=-1)
    return np.where(inside & free, xi**3 * (a - xi) ** 3 / (3 * EI * a**3), 0.0)


def static_contact(K0_solve, n: int, dofs, N, r, CH, train, loads_N, c_local=0.0):
    """Static equilibrium with Hertzian contact.

    The half car (and the sprung mass) is statically determinate on its wheels, so the contact
    forces are the static wheel loads P_i; the rail sags under them (``K0_solve(f)`` gives the
    infrastructure's displacements under the loads f, with its hanging sleepers where it has
    some), each wheel sits δ_i = (P_i/C_H)^{2/3} below the rail surface (C_H of the axle) (whose point under the
    load sags by N·u plus the in-element ``c_local``·P), and the suspension follows:
    K_v q = f_v + Bᵀ(k_p z). Returns (u, q with the wheel DOFs, F).
    """
    f = np.zeros(n)
    np.add.at(f, dofs, -N * loads_N[:, None])
    u = K0_solve(f)
    z = (N * u[dofs]).sum(axis=1) - c_local * loads_N + r - (loads_N / CH) ** (2.0 / 3.0)
    q, start = [], 0
    for veh in train.vehicles:
        zw = z[start:start + veh.n_wheels]
        q.append(np.linalg.solve(veh.stiffness, veh.gravity_load_N
                                 + veh.wheel_map.T @ (veh.primary_stiffness_N_m * zw)))
        q.append(zw)
        start += veh.n_wheels
    return u, np.concatenate(q), loads_N.copy()


def simulate_hertz(infra, train, profile, settings, record_dofs, cache=None):
    """One crossing with Hertzian wheel–rail contact (RawResponse as the bonded solver).

    ``cache``: as for `bonded.simulate_bonded`; the factorised operators are shared with every
    crossing (bonded or Hertzian) of ``infra`` at the same Δt and scheme."""
    clock = time.perf_counter
    t0 = clock()
    lay = infra.layout
    t_s = time_grid(lay.travel_m, train.speed_m_s, settings.max_frequency_hz, settings.dt_s)
    nm = newmark_constants(*scheme(settings.newmark), t_s[1] - t_s[0])
    shared = cached_operators(infra, settings, t_s[1] - t_s[0], nm, cache)
    ops = shared.ops
    fac, inv = ops.fac, ops.fac.inverse_perm
    t_factor = clock()
    x_front, wheels = wheel_kinematics(infra, train, t_s, profile, False)
    dofs_p = inv[wheels.dofs]
    nw = train.n_wheels
    CH = np.full(nw, axle_hertz_coefficient(settings))
    M, C, K, f, wheel_index = wheel_vehicle_matrices(train)
    loads = -np.concatenate([static_wheel_loads_N(veh) for veh in train.vehicles])

    supports = unilateral_supports(infra)
    if len(supports[1]) or shared.static is None:   # hanging sleepers: active set (coupled)
        def K0_solve(f):
            return with_supports(lambda A, b: spla.spsolve(A.tocsc(), b), static_stiffness(infra),
                                  f, supports, infra.n_dofs)[0]
    else:
        K0_solve = shared.static.solve
    free = ~infra.fixed[wheels.dofs[0]]
    c_local = local_compliance(infra, wheels)
    u0, q0, F0 = static_contact(K0_solve, infra.n_dofs, wheels.dofs[0], wheels.N[0] * free,
                                wheels.r_m[0], CH, train, -loads, c_local[0])
    closed0 = touching_at_rest(u0, supports)                # as the static active set ends
    t_setup = clock()

    z = shared.z
    G_nn = point_compliance(z.rows, z.lo, z.hi, z.index, dofs_p, wheels.N)
    Av_inv = np.linalg.inv(K + nm[0] * M + nm[1] * C)
    Cveh = np.ascontiguousarray(Av_inv[np.ix_(wheel_index, wheel_index)])
    t_schur = clock()

    nt = len(t_s)
    rec = np.asarray(record_dofs, np.int64)
    out = {k: np.empty((nt, len(rec))) for k in ("u", "v", "a")}
    outq = {k: np.empty((nt, len(q0))) for k in ("q", "qd", "qdd")}
    outw = {k: np.empty((nt, nw)) for k in ("z", "zd", "zdd", "F")}
    iterations = np.zeros(nt, np.int64)
    nh = len(shared.h_k)
    hforce = np.zeros((nt, nh))
    hclosed = np.zeros((nt, nh), bool)
    u = u0[fac.perm].copy()
    q = q0.copy()
    F = F0.copy()
    none = np.zeros((0, 0, 0))
    path = WheelPath(dofs_p, wheels.N, wheels.dN, wheels.d2N, none, none, wheels.r_m,
                     wheels.r_dot_m_s, wheels.r_ddot_m_s2)
    contact = HertzContact(CH, wheel_index, M, C, Av_inv, f, Cveh, G_nn, c_local)
    recording = Recording(inv[rec], out["u"], out["v"], out["a"], outq["q"], outq["qd"], outq["qdd"],
                          outw["z"], outw["zd"], outw["zdd"], outw["F"], hforce, hclosed, iterations)
    capped = integrate_hertz(kernel_operators(shared, nm), path, contact,
                             compliance(z, use_correction(z, nw)), kernel_supports(shared),
                             closed0.copy(), u, q, F, recording)
    t_end = clock()
    if capped:
        log.warning("hanging sleepers: the support active set hit its cap of %d passes in %d steps",
                    ACTIVE_SET_MAX_ITERATIONS, capped)
    check_divergence(outw["F"], out["u"], loads, t_s, settings)
    keep = np.setdiff1d(np.arange(len(q0)), wheel_index)
    return RawResponse(
        t_s=t_s, x_front_m=x_front, wheels=wheels, record_dofs=rec,
        u=out["u"], v=out["v"], a=out["a"], q=outq["q"][:, keep], qd=outq["qd"][:, keep],
        qdd=outq["qdd"][:, keep], wheel_disp_m=outw["z"], wheel_vel_m_s=outw["zd"],
        wheel_accel_m_s2=outw["zdd"], contact_force_N=outw["F"], static_wheel_load_N=loads,
        dt_s=t_s[1] - t_s[0], n_dofs=infra.n_dofs + len(q0), bandwidth=fac.bandwidth,
        support_force_N=hforce, support_closed=hclosed,
        active_set_passes=iterations,
        timings_s={"factorize": t_factor - t0, "setup": t_setup - t_factor,
                   "schur": t_schur - t_setup, "integrate": t_end - t_schur})
