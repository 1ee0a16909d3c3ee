"""Convergence rates in element size h and time step Δt (STYLE item 24).

Rates come from ``np.polyfit(log h, log err, 1)`` and must lie in a band; each study also caps
the absolute error of its finest member, so a rate met at a wrong level still fails.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ttbsense.simulation import build, simulate

from conftest import EI, L, MU, P, beam_scenario

def rate(h, err) -> float:
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


# ---------------------------------------------------------------------------------------------
# Element size
# ---------------------------------------------------------------------------------------------

SS_EXACT = np.arange(1, 4) ** 2 * math.pi / (2 * L**2) * math.sqrt(EI / MU)
FF_BETA_L = np.array([brentq(lambda b: math.cos(b) * math.cosh(b) - 1, lo, hi)
                      for lo, hi in ((4.0, 5.0), (7.0, 8.5), (10.0, 11.5))])
FF_EXACT = FF_BETA_L**2 / (2 * math.pi * L**2) * math.sqrt(EI / MU)


@pytest.mark.parametrize("supports, exact", [("simply_supported", SS_EXACT), ("fixed_fixed", FF_EXACT)])
def test_frequency_convergence_in_element_size(supports, exact):
    """Hermite beam + consistent mass: f_n error ~ h⁴. Rate of modes 1–3 in [3.5, 4.5] over
    6…24 elements; relative error at 24 elements ≤ 1e-4 (each mode)."""
    n_el = np.array([6, 8, 12, 16, 24])
    f = np.array([build(beam_scenario(n_el=n, supports=supports)).infrastructure.bridge_frequencies_hz[:3]
                  for n in n_el])
    err = np.abs(f / exact - 1)                     # (n_meshes, 3)
    for mode in range(3):
        slope = rate(L / n_el, err[:, mode])
        assert 3.5 <= slope <= 4.5, (supports, mode + 1, slope, err[:, mode])
        assert err[-1, mode] <= 1e-4


def test_static_section_deflection_convergence_in_element_size():
    """Odd element counts put midspan inside an element; with the load at midspan the nodal values
    are exact and the Hermite interpolation misses exactly the clamped-element deflection
    P h³/(192EI), i.e. a relative error (h/L)³/4: rate in [2.8, 3.2], error equal to that formula
    (rtol 1e-6) and ≤ 5e-5 at 21 elements."""
    n_el = np.array([5, 7, 9, 11, 15, 21])
    w_exact = P * L**3 / (48 * EI)
    err = []
    for n in n_el:
        r = simulate(beam_scenario(n_el=int(n), dt=0.02, fmax=25.0))
        k = int(np.argmin(np.abs(r.vehicles[0].wheel_x_m[:, 0] - L / 2)))
        assert abs(r.vehicles[0].wheel_x_m[k, 0] - L / 2) <= 1e-9
        err.append(abs(-r.sections[0].static_disp_m[k] / w_exact - 1))
    err = np.array(err)
    slope = rate(L / n_el, err)
    assert 2.8 <= slope <= 3.2, (slope, err)
    np.testing.assert_allclose(err, 1 / (4 * n_el.astype(float) ** 3), rtol=1e-6)
    assert err[-1] <= 5e-5


# ---------------------------------------------------------------------------------------------
# Time step (Newmark average acceleration, second order)
# ---------------------------------------------------------------------------------------------

STEPS_PER_S = np.array([50, 100, 200, 400, 800])   # Δt = 20 … 1.25 ms; T = L/v = 1 s
REFERENCE_STEPS_PER_S = 12800
T_PROBE = 0.5


def _at_probe(r, pick):
    k = int(round(T_PROBE / r.dt_s))
    assert abs(r.t_s[k] - T_PROBE) <= 1e-9
    return pick(r)[k]


def _dt_study(pick, **kwargs):
    values = {}
    for n in [*STEPS_PER_S, REFERENCE_STEPS_PER_S]:
        dt = 1.0 / n
        values[n] = _at_probe(simulate(beam_scenario(dt=dt, fmax=0.5 / dt, **kwargs)), pick)
    ref = values[REFERENCE_STEPS_PER_S]
    err = np.array([abs(values[n] - ref) for n in STEPS_PER_S]) / abs(ref)
    return rate(1.0 / STEPS_PER_S, err), err


def test_time_step_convergence_sprung_mass():
    """Coupled sprung mass (VBI-2D case, 20 elements): body displacement at t = 0.5 s vs
    Δt = 1/12800 s. Rate in [1.7, 2.3]; relative error at Δt = 1.25 ms ≤ 1e-5."""
    slope, err = _dt_study(lambda r: r.vehicles[0].disp[:, 0], n_el=20, interaction=True)
    assert 1.7 <= slope <= 2.3, (slope, err)
    assert err[-1] <= 1e-5


def test_time_step_convergence_moving_force():
    """Moving force on the ζ = 2 % beam (Rayleigh damping keeps unresolved high modes out of the
    asymptotic range): midspan displacement at t = 0.5 s. Rate in [1.7, 2.3]; error at 1.25 ms
    ≤ 5e-4."""
    slope, err = _dt_study(lambda r: r.sections[0].disp_m, n_el=20, zeta=0.02)
    assert 1.7 <= slope <= 2.3, (slope, err)
    assert err[-1] <= 5e-4


def test_time_step_convergence_contact_force():
    """Coupled sprung mass on the ζ = 2 % beam: contact force at t = 0.5 s (it reads the beam under
    the wheel, so the high modes are damped as above). Rate in [1.7, 2.3]; error at 1.25 ms ≤ 1e-5."""
    slope, err = _dt_study(lambda r: r.vehicles[0].contact_force_N[:, 0], n_el=20, interaction=True,
                           zeta=0.02)
    assert 1.7 <= slope <= 2.3, (slope, err)
    assert err[-1] <= 1e-5
