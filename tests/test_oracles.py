"""Physics oracles: closed forms and published benchmarks (validation_oracles.md B.1, B.2, B.4, B.5).

Every closed-form number is re-derived here from its formula; only the published VBI-2D values
(B.2, read from the VBI-2D ``Verification/*.mat`` files) are quoted. Sign convention of ttbsense:
up positive, so a downward deflection is negative; the modal formulas below are written with the
load and the deflection positive downward and flipped once where they meet the simulation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import simpson, solve_ivp
from scipy.optimize import brentq

from ttbsense.catalog import get_bridge, get_vehicle
from ttbsense.scenario import Scenario
from ttbsense.simulation import build, simulate

from conftest import EI, F1, G, K_V, L, M_V, MU, P, beam_scenario

def speed_for(alpha: float, f1: float = F1, length: float = L) -> float:
    """v = α·2·f1·L (B.1 speed parameter α = πv/(L ω1))."""
    return alpha * 2 * f1 * length


# ---------------------------------------------------------------------------------------------
# Modal oracle (B.1): exact solution of every modal ODE, forced phase and free vibration after.
# ---------------------------------------------------------------------------------------------

def modal_force_response(t, omega, zeta, F, Omega, T):
    """Exact q(t), q̇(t) of q̈ + 2ζωq̇ + ω²q = F·sin(Ωt)·H(T − t), q(0) = q̇(0) = 0.

    Works for under- and over-damped modes (complex roots s = ω(−ζ ± √(ζ² − 1))). Undamped exact
    resonance (Ω = ω) is taken as the limit through a 1e-7 relative detuning. Returns (nt, n_modes).
    """
    t = np.asarray(t, float)[:, None]
    om, ze, Fc, Om = (a[None, :] for a in np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(x, float)) for x in (omega, zeta, F, Omega))))
    near = (np.abs(om**2 - Om**2) < 1e-9 * om**2) & (ze == 0)
    Om = np.where(near, Om * (1 + 1e-7), Om)
    H = Fc / (om**2 - Om**2 + 2j * ze * om * Om)        # particular solution Im(H e^{iΩt})
    disc = np.sqrt((ze**2 - 1).astype(complex))
    s1, s2 = om * (-ze + disc), om * (-ze - disc)

    def homogeneous(q0, qd0, tau):
        c1 = (qd0 - s2 * q0) / (s1 - s2)
        c2 = q0 - c1
        e1, e2 = np.exp(s1 * tau), np.exp(s2 * tau)
        return (c1 * e1 + c2 * e2).real, (c1 * s1 * e1 + c2 * s2 * e2).real

    def forced(tt):
        qp = (H * np.exp(1j * Om * tt)).imag
        qpd = (1j * Om * H * np.exp(1j * Om * tt)).imag
        qh, qhd = homogeneous(-H.imag, -(1j * Om * H).imag, tt)
        return qp + qh, qpd + qhd

    q, qd = forced(np.minimum(t, T))
    qT, qdT = forced(np.full((1, 1), float(T)))
    qf, qfd = homogeneous(qT, qdT, np.maximum(t - T, 0.0))
    after = t > T
    return np.where(after, qf, q), np.where(after, qfd, qd)


def modal_midspan(t, *, v, P_N=P, length=L, EI_=EI, mu=MU, zetas=None, n_modes=100, delay=0.0):
    """Midspan deflection (positive down) of a SS beam under one force P entering at t = delay."""
    j = np.arange(1, n_modes + 1)
    omega = (j * np.pi / length) ** 2 * math.sqrt(EI_ / mu)
    zeta = np.zeros(n_modes) if zetas is None else zetas(omega)
    tau = np.asarray(t, float) - delay
    q, _ = modal_force_response(np.maximum(tau, 0.0), omega, zeta, 2 * P_N / (mu * length),
                                j * np.pi * v / length, length / v)
    q[tau < 0] = 0.0
    return q @ np.sin(j * np.pi / 2)


def rayleigh_zetas(zeta: float):
    """ζ_n = a/(2ω_n) + bω_n/2 with (a, b) fitted to ζ at the first two modes."""
    def zetas(omega):
        w1, w2 = omega[0], omega[1]
        a, b = 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)
        return a / (2 * omega) + b * omega / 2
    return zetas


def test_modal_oracle_matches_fryba_closed_form_and_ode():
    """The oracle itself: B.1's undamped series, and solve_ivp for damped/overdamped modes."""
    alpha = 0.5
    v = speed_for(alpha)
    t = np.linspace(0, L / v, 401)
    w0 = 2 * P * L**3 / (math.pi**4 * EI)
    om = math.pi * v / L
    j = np.arange(1, 101)
    om_j = (j * math.pi / L) ** 2 * math.sqrt(EI / MU)
    series = w0 * np.sum((1 / j**4) / (1 - alpha**2 / j**2) * (
        np.sin(j * om * t[:, None]) - (alpha / j) * np.sin(om_j * t[:, None])) * np.sin(j * np.pi / 2), axis=1)
    ours = modal_midspan(t, v=v)
    assert np.abs(ours - series).max() <= 1e-10 * np.abs(series).max()

    # one under-damped and one over-damped mode, forced then free, against a tight solve_ivp
    T = 0.3
    for omega, zeta in ((20.0, 0.02), (50.0, 1.7)):
        F, Om = 3.0, 7.0

        def rhs(tt, y):
            return [y[1], F * math.sin(Om * tt) * (tt <= T) - 2 * zeta * omega * y[1] - omega**2 * y[0]]
        ts = np.linspace(0, 0.8, 81)
        forced = solve_ivp(rhs, (0, T), [0, 0], t_eval=ts[ts <= T], dense_output=True,
                           rtol=1e-11, atol=1e-14)
        free = solve_ivp(rhs, (T, 0.8), forced.sol(T), t_eval=ts[ts > T], rtol=1e-11, atol=1e-14)
        ref = np.concatenate([forced.y[0], free.y[0]])
        q, _ = modal_force_response(ts, omega, zeta, F, Om, T)
        assert np.abs(q[:, 0] - ref).max() <= 1e-7 * np.abs(ref).max()


# ---------------------------------------------------------------------------------------------
# Static deflection and bending moment
# ---------------------------------------------------------------------------------------------

def ss_midspan_deflection(a, P_N=P, length=L, EI_=EI):
    """Midspan deflection (down) of a SS beam, point load at a: P·a'(3L² − 4a'²)/(48EI), a' = min(a, L−a)."""
    a = np.minimum(a, length - a)
    return P_N * a * (3 * length**2 - 4 * a**2) / (48 * EI_)


def ff_midspan_deflection(a, P_N=P, length=L, EI_=EI):
    """Midspan deflection (down) of a clamped–clamped beam, load at a ≥ L/2 (mirrored otherwise):
    y(x) = P b² x² (3aL − (3a + b)x)/(6EIL³) for x ≤ a, b = L − a."""
    a = np.maximum(a, length - a)
    b = length - a
    x = length / 2
    return P_N * b**2 * x**2 * (3 * a * length - (3 * a + b) * x) / (6 * EI_ * length**3)


@pytest.mark.parametrize("supports, closed_form, coefficient", [
    ("simply_supported", ss_midspan_deflection, 48), ("fixed_fixed", ff_midspan_deflection, 192)])
def test_static_midspan_deflection(supports, closed_form, coefficient):
    """max quasi-static midspan deflection = PL³/(48EI) (SS) or PL³/(192EI) (FF), 1e-6 relative;
    the whole influence-line history too (Hermite elements are nodally exact)."""
    r = simulate(beam_scenario(speed=25.0, n_el=20, supports=supports, fmax=50))
    veh = r.vehicles[0]
    assert_allclose(veh.static_wheel_load_N, [P], rtol=1e-12)
    exact_max = P * L**3 / (coefficient * EI)
    sec = r.sections[0]
    mid_node = int(np.argmin(np.abs(r.bridge.x_m - L / 2)))
    assert abs(r.bridge.x_m[mid_node] - L / 2) <= 1e-12
    for history in (sec.static_disp_m, r.bridge.static_disp_m[mid_node]):
        assert abs(-history.min() / exact_max - 1) <= 1e-6
    a = veh.wheel_x_m[:, 0]                       # approach 0: bridge-local = track coordinate
    on = (a >= 0) & (a <= L)
    expected = -closed_form(np.clip(a, 0, L)) * on
    assert np.abs(sec.static_disp_m - expected).max() <= 1e-9 * exact_max


@pytest.mark.parametrize("supports, coefficient", [("simply_supported", 4), ("fixed_fixed", 8)])
def test_static_midspan_bending_moment(supports, coefficient):
    """Quasi-static midspan bending moment with the load on the midspan node: PL/4 (SS), PL/8 (FF)."""
    r = simulate(beam_scenario(speed=25.0, n_el=20, supports=supports, fmax=50))
    k = int(np.argmin(np.abs(r.vehicles[0].wheel_x_m[:, 0] - L / 2)))
    assert abs(r.vehicles[0].wheel_x_m[k, 0] - L / 2) <= 1e-9
    moment = r.sections[0].static_bending_moment_Nm[k]
    assert abs(moment / (P * L / coefficient) - 1) <= 1e-6


def test_static_four_axle_influence_line_default_bridge():
    """B.4 static part: Manchester axles (0, 2.56, 19, 21.56 m) on the 50 m bridge: the quasi-static
    midspan history equals Σ_i P·a_i(3L² − 4a_i²)/(48EI) at every step (1e-9 of the maximum)."""
    bridge = get_bridge("Xia2003_50m")
    r = simulate(Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 120}, "track": {"preset": "none"},
        "bridge": {"preset": "Xia2003_50m"},
        "geometry": {"approach_length_m": 0, "after_length_m": 0, "bridge_element_length_m": 0.5},
        "solver": {"interaction": False, "max_frequency_hz": 100},
        "output": {"sections_m": [25.0]}}))
    veh = r.vehicles[0]
    spec = get_vehicle("Manchester_Benchmark")
    axle_load = spec.total_mass_kg * G / 4      # symmetric vehicle: a quarter of the weight per axle
    assert_allclose(veh.static_wheel_load_N, np.full(4, axle_load), rtol=1e-9)
    a = veh.wheel_x_m
    on = (a >= 0) & (a <= bridge.length_m)
    expected = -np.sum(ss_midspan_deflection(np.clip(a, 0, bridge.length_m), axle_load,
                                             bridge.length_m, bridge.EI_Nm2) * on, axis=1)
    got = r.sections[0].static_disp_m
    assert np.abs(got - expected).max() <= 1e-9 * np.abs(expected).max()


# ---------------------------------------------------------------------------------------------
# Natural frequencies of the bare beam
# ---------------------------------------------------------------------------------------------

def bridge_frequencies(supports, n_el, length=L):
    return build(beam_scenario(speed=25.0, n_el=n_el, supports=supports, length=length)
                 ).infrastructure.bridge_frequencies_hz


def test_frequencies_simply_supported():
    """f_n = n²π/(2L²)·√(EI/μ), n = 1..3, 100 elements: rtol 1e-6 (asked: 1e-4)."""
    n = np.arange(1, 4)
    exact = n**2 * math.pi / (2 * L**2) * math.sqrt(EI / MU)
    assert_allclose(bridge_frequencies("simply_supported", 100)[:3], exact, rtol=1e-6)
    r = simulate(beam_scenario(speed=25.0, n_el=100, fmax=20))     # what a Result reports
    assert_allclose(r.bridge.frequencies_hz[:3], exact, rtol=1e-6)


def test_frequencies_fixed_fixed():
    """cos βL·cosh βL = 1: βL = 4.7300, 7.8532; f = (βL)²/(2πL²)·√(EI/μ), rtol 1e-6."""
    beta_l = np.array([brentq(lambda b: math.cos(b) * math.cosh(b) - 1, lo, hi)
                       for lo, hi in ((4.0, 5.0), (7.0, 8.5))])
    assert_allclose(beta_l, [4.7300, 7.8532], atol=5e-5)     # the published 4-decimal roots
    exact = beta_l**2 / (2 * math.pi * L**2) * math.sqrt(EI / MU)
    assert_allclose(bridge_frequencies("fixed_fixed", 100)[:2], exact, rtol=1e-6)


def test_frequencies_two_equal_spans():
    """Two equal continuous spans: f1 = the single-span SS value of L/2 (antisymmetric mode)."""
    exact = math.pi / (2 * (L / 2) ** 2) * math.sqrt(EI / MU)
    assert abs(bridge_frequencies("continuous_2", 100)[0] / exact - 1) <= 1e-6


# ---------------------------------------------------------------------------------------------
# Frýba moving force (B.1)
# ---------------------------------------------------------------------------------------------

def fryba_case(alpha, zeta=0.0, fmax=500.0, periods_after=1.0):
    """Simulated and modal midspan histories (positive down) on the same time samples."""
    v = speed_for(alpha)
    r = simulate(beam_scenario(speed=v, n_el=50, zeta=zeta, fmax=fmax, after=periods_after * v / F1))
    sim = -r.sections[0].disp_m
    oracle = modal_midspan(r.t_s, v=v, zetas=rayleigh_zetas(zeta) if zeta else None)
    return r, sim, oracle


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 1.0])
def test_fryba_daf_undamped(alpha):
    """DAF = max|w_mid|/(PL³/48EI) over the same samples (forced phase and one period after):
    simulation vs 100-mode closed form ≤ 0.5 %; the histories within 1 % of the static deflection."""
    r, sim, oracle = fryba_case(alpha)
    w_static = P * L**3 / (48 * EI)
    daf_sim, daf_ref = np.abs(sim).max() / w_static, np.abs(oracle).max() / w_static
    assert abs(daf_sim / daf_ref - 1) <= 5e-3, (daf_sim, daf_ref)
    assert np.abs(sim - oracle).max() <= 1e-2 * w_static


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [0.618, 1.5, 2.0])
def test_fryba_daf_undamped_free_vibration_maxima(alpha):
    """α = 0.618 (midspan maximum) and α > 1 (maximum in free vibration), finer step: ≤ 0.5 %."""
    r, sim, oracle = fryba_case(alpha, fmax=2000.0, periods_after=1.5)
    assert abs(np.abs(sim).max() / np.abs(oracle).max() - 1) <= 5e-3
    if alpha > 1:
        leaves = r.t_s > L / speed_for(alpha)
        assert np.abs(oracle[leaves]).max() > np.abs(oracle[~leaves]).max()   # B.1 remark


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 1.0])
def test_fryba_daf_damped(alpha):
    """ζ = 2 % Rayleigh (exact at modes 1 and 2): modal ODEs with ζ_n = a/(2ω_n) + bω_n/2, ≤ 0.5 %."""
    zeta = 0.02
    r, sim, oracle = fryba_case(alpha, zeta=zeta)
    w1, w2 = 2 * math.pi * r.bridge.frequencies_hz[:2]
    a, b = r.infrastructure.bridge_rayleigh
    assert_allclose([a / (2 * w1) + b * w1 / 2, a / (2 * w2) + b * w2 / 2], [zeta, zeta], rtol=1e-9)
    assert abs(np.abs(sim).max() / np.abs(oracle).max() - 1) <= 5e-3
    assert np.abs(sim - oracle).max() <= 1e-2 * P * L**3 / (48 * EI)


def mode1_amplitude_after(r, v):
    """Amplitude √(q1² + (q̇1/ω1)²) of the sin(πx/L) component after the load has left (mean, spread)."""
    x = r.bridge.x_m
    shape = np.sin(np.pi * x / L)[:, None]
    q1 = 2 / L * simpson(r.bridge.disp_m * shape, x=x, axis=0)
    q1d = 2 / L * simpson(r.bridge.vel_m_s * shape, x=x, axis=0)
    omega1 = 2 * math.pi * r.bridge.frequencies_hz[0]
    amp = np.hypot(q1, q1d / omega1)
    after = r.t_s > L / v + 1e-9
    return amp[after].mean(), amp[after].std(), after


@pytest.mark.parametrize("alpha", [0.25, 0.5, 0.7])
def test_free_vibration_amplitude_after_the_force(alpha):
    """B.1: A_1 = w0·2α/(1 − α²)·|cos(π/(2α))|, w0 = 2PL³/(π⁴EI): rtol 0.5 %, constant to 0.1 %."""
    v = speed_for(alpha)
    r = simulate(beam_scenario(speed=v, n_el=50, after=2 * v / F1))
    mean, spread, _ = mode1_amplitude_after(r, v)
    w0 = 2 * P * L**3 / (math.pi**4 * EI)
    exact = w0 * 2 * alpha / (1 - alpha**2) * abs(math.cos(math.pi / (2 * alpha)))
    assert abs(mean / exact - 1) <= 5e-3
    assert spread <= 1e-3 * mean


def test_cancellation_at_alpha_one_third():
    """B.1/B.5 cancellation: the mode-1 free vibration after one force vanishes at α = 1/3;
    residual < 5 % of the α = 0.5 amplitude (mode-1 projection and raw midspan displacement)."""
    out = {}
    for alpha in (1 / 3, 0.5):
        v = speed_for(alpha)
        r = simulate(beam_scenario(speed=v, n_el=50, after=2 * v / F1))
        amp, _, after = mode1_amplitude_after(r, v)
        out[alpha] = amp, np.abs(r.sections[0].disp_m[after]).max()
    assert out[1 / 3][0] / out[0.5][0] < 0.05
    assert out[1 / 3][1] / out[0.5][1] < 0.05


# ---------------------------------------------------------------------------------------------
# Moving sprung mass (B.2, VBI-2D verification set)
# ---------------------------------------------------------------------------------------------

def vbi2d_ramp(tmp_path):
    """VBI-2D profile: 10 mm linear ramp between L/3 and L/2, sampled every mm (pchip ≈ linear)."""
    x = np.linspace(0, L, 25001)
    h = np.interp(x, [0, L / 3, L / 2, L], [0, 0, 0.01, 0.01])
    path = tmp_path / "vbi2d_ramp.csv"
    np.savetxt(path, np.c_[x, h], delimiter=",", header="x_m,r_m", comments="")
    return {"file": str(path)}


def midspan_peak(r):
    d = r.sections[0].disp_m
    k = int(np.argmin(d))
    return d[k], r.t_s[k]


def test_sprung_mass_vbi2d():
    """Sprung vehicle, 60 elements, Δt = 1 ms: −0.4185451 mm (analytical) ≤ 0.5 %, −0.4185303 mm
    (VBI-2D FE) ≤ 0.05 %, peak at 0.436 s ± 2 ms."""
    r = simulate(beam_scenario(speed=25.0, n_el=60, interaction=True))
    assert r.dt_s == pytest.approx(1e-3, rel=1e-12)
    peak, t_peak = midspan_peak(r)
    assert abs(peak / -0.4185451e-3 - 1) <= 5e-3
    assert abs(peak / -0.4185303e-3 - 1) <= 5e-4
    assert abs(t_peak - 0.436) <= 2e-3


def test_sprung_mass_vbi2d_ramp(tmp_path):
    """+ ramp (10 mm over L/3→L/2): −0.4672101 mm ≤ 0.5 %, VBI-2D FE −0.4671704 mm ≤ 0.05 %, 0.454 s."""
    r = simulate(beam_scenario(speed=25.0, n_el=60, interaction=True, irregularity=vbi2d_ramp(tmp_path)))
    peak, t_peak = midspan_peak(r)
    assert abs(peak / -0.4672101e-3 - 1) <= 5e-3
    assert abs(peak / -0.4671704e-3 - 1) <= 5e-4
    assert abs(t_peak - 0.454) <= 2e-3


@pytest.mark.parametrize("compat", [False, True])
def test_sprung_mass_vbi2d_damped(tmp_path, compat):
    """VBI-2D 'DampOn' = ramp + c_V = 40e4 N s/m (the B.2 rows are cumulative: V01 sets
    ramp_on = 1 with damp_on = 1): −0.4625974 mm ≤ 0.5 %, peak at 0.424 s ± 2 ms. With the TTB-2D
    backward-difference profile rate (ttb2d_compat, as VBI-2D's h_dot) also the VBI-2D FE value
    −0.4624059 mm ≤ 0.05 %."""
    r = simulate(beam_scenario(speed=25.0, n_el=60, interaction=True, damping=40e4,
                               irregularity=vbi2d_ramp(tmp_path), solver_extra={"ttb2d_compat": compat}))
    peak, t_peak = midspan_peak(r)
    assert abs(peak / -0.4625974e-3 - 1) <= 5e-3
    assert abs(t_peak - 0.424) <= 2e-3
    if compat:
        assert abs(peak / -0.4624059e-3 - 1) <= 5e-4


def sprung_mass_modal_ode_midspan(t_eval, n_dynamic=6, n_static=200):
    """Continuous-time oracle of the sprung mass on the SS beam (B.2 [C] recomputation).

    Modes 1..n_dynamic are integrated (DOP853); modes up to n_static enter quasi-statically
    through the contact flexibility C_s(t) = Σ 2φ_j²/(μLω_j²), so the contact force
    f = (m g − k u + k Σφ_j q_j)/(1 + k C_s) (pushing the beam down) is algebraic. u is the body
    displacement from its rigid-ground static sag; all start at rest, the vehicle at x = 0.
    Returns the midspan displacement (up positive, like ttbsense) at t_eval.
    """
    v = 25.0
    j = np.arange(1, n_dynamic + 1)
    js = np.arange(n_dynamic + 1, n_static + 1)
    om = (j * np.pi / L) ** 2 * math.sqrt(EI / MU)
    oms = (js * np.pi / L) ** 2 * math.sqrt(EI / MU)
    cs_w = 2 / (MU * L * oms**2)

    def contact(t, q, u):
        ph = np.sin(np.multiply.outer(t, j) * np.pi * v / L)
        phs = np.sin(np.multiply.outer(t, js) * np.pi * v / L)
        cs = phs**2 @ cs_w
        f = (M_V * G - K_V * u + K_V * (ph * q).sum(-1)) / (1 + K_V * cs)
        return ph, phs, f, cs

    def rhs(t, y):
        q, qd, u, ud = y[:n_dynamic], y[n_dynamic:2 * n_dynamic], y[-2], y[-1]
        ph, _, f, cs = contact(t, q, u)
        wc = ph @ q - cs * f
        return np.concatenate([qd, -om**2 * q - 2 / (MU * L) * f * ph, [ud, -K_V * (u - wc) / M_V]])

    sol = solve_ivp(rhs, (0, L / v), np.zeros(2 * n_dynamic + 2), method="DOP853", rtol=1e-9,
                    atol=1e-15, dense_output=True)
    Y = sol.sol(t_eval)
    q, u = Y[:n_dynamic].T, Y[-2]
    ph, phs, f, _ = contact(np.asarray(t_eval), q, u)
    return q @ np.sin(j * np.pi / 2) - (phs * np.sin(js * np.pi / 2)) @ cs_w * f


@pytest.mark.slow
def test_sprung_mass_converges_to_continuous_time_oracle():
    """Δt = 0.1 ms: peak vs the in-test modal ODE (−0.41863 mm at 0.4362 s in B.2 [C]) ≤ 0.005 %;
    peak time within 0.2 ms."""
    r = simulate(beam_scenario(speed=25.0, n_el=60, interaction=True, fmax=5000))
    peak, t_peak = midspan_peak(r)
    t = np.linspace(0.40, 0.47, 7001)
    w = sprung_mass_modal_ode_midspan(t)
    k = int(np.argmin(w))
    assert abs(peak / w[k] - 1) <= 5e-5, (peak, w[k])
    assert abs(t_peak - t[k]) <= 2e-4


# ---------------------------------------------------------------------------------------------
# TTB-2D default bridge, beam only, moving forces (B.4)
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("speed_km_h, b4_mm", [(120, 0.5408), (200, 0.6064), (250, 0.6466)])
def test_default_bridge_four_moving_forces(speed_km_h, b4_mm):
    """Manchester axles as four moving forces on the Xia 50 m bridge, Rayleigh ζ = 1 %, no track:
    peak midspan deflection vs modal superposition (60 modes, ζ_n Rayleigh) ≤ 0.5 %, and inside a
    ±2 % sanity band around the B.4 [C] table value (computed there with 20 modes, constant ζ)."""
    bridge = get_bridge("Xia2003_50m")
    r = simulate(Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": speed_km_h}, "track": {"preset": "none"},
        "bridge": {"preset": "Xia2003_50m"},
        "geometry": {"approach_length_m": 0, "after_length_m": 0, "bridge_element_length_m": 0.5},
        "solver": {"interaction": False, "max_frequency_hz": 500},
        "output": {"sections_m": [25.0]}}))
    v = speed_km_h / 3.6
    axle_load = get_vehicle("Manchester_Benchmark").total_mass_kg * G / 4
    offsets = r.x_front_m[0] - r.vehicles[0].wheel_x_m[0]           # 0, 2.56, 19, 21.56 m
    assert_allclose(offsets, [0, 2.56, 19.0, 21.56], atol=1e-9)
    oracle = sum(modal_midspan(r.t_s, v=v, P_N=axle_load, length=bridge.length_m, EI_=bridge.EI_Nm2,
                               mu=bridge.mass_kg_m, zetas=rayleigh_zetas(bridge.damping_ratio),
                               n_modes=60, delay=d / v) for d in offsets)
    peak = -r.sections[0].disp_m.min()
    assert abs(peak / oracle.max() - 1) <= 5e-3
    assert abs(peak / (b4_mm * 1e-3) - 1) <= 2e-2
