"""Hertzian wheel–rail contact that can separate (solver.contact = "hertz")."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from ttbsense.errors import ScenarioError
from ttbsense.scenario import Scenario
from ttbsense.simulation import build, simulate
from ttbsense.linalg.banded import factorize, narrow_ordering
from ttbsense.solver.crossing import wheel_kinematics
from ttbsense.solver.hertz import axle_hertz_coefficient, local_compliance, static_contact, zhai_chen_coefficient
from ttbsense.solver.newmark import time_grid
from ttbsense.vehicle import static_wheel_loads_N

REFERENCE = Path(__file__).parent / "reference" / "S1_smooth" / "summary.json"
BASE = {"train": {"preset": "Manchester_x1", "speed_km_h": 120}, "output": {"sections_m": [25.0]}}


@lru_cache(maxsize=None)
def run(CH=None, **solver):
    return simulate(Scenario.from_dict({**BASE, "solver": {"contact": "hertz", "hertz_coefficient_N_m1_5": CH,
                                                           **solver}}))


def test_zhai_chen_coefficient():
    G = 4.57e-8 * 0.46 ** -0.149
    assert zhai_chen_coefficient(0.46) == pytest.approx(G ** -1.5, rel=1e-12)
    assert 8e10 < zhai_chen_coefficient(0.46) < 9e10


def test_static_compression_of_the_2d_axle_is_half_its_load_over_one_wheels_CH():
    """Each of the axle's two wheels carries P/2: δ = ((P/2)/C_H)^(2/3) with one wheel's Zhai/Chen
    C_H (0.074 mm under 109 kN; a single wheel under the whole axle load would sink 0.117 mm)."""
    sc = Scenario.from_dict({**BASE, "solver": {"contact": "hertz"}})
    assert axle_hertz_coefficient(sc.solver) == 2 * zhai_chen_coefficient(0.46)
    model = build(sc)
    infra, train = model.infrastructure, model.train
    t = time_grid(infra.layout.travel_m, train.speed_m_s, 500.0)
    _, wheels = wheel_kinematics(infra, train, t, model.profile, False)
    import scipy.sparse as sp
    K0 = infra.stiffness + sp.diags(infra.fixed.astype(float))
    fac = factorize(K0, narrow_ordering(K0, infra.dof_x_m))
    P = np.concatenate([static_wheel_loads_N(v) for v in train.vehicles])
    CH = np.full(4, axle_hertz_coefficient(sc.solver))
    c_loc = local_compliance(infra, wheels)[0]
    u, q, F = static_contact(fac.solve, infra.n_dofs, wheels.dofs[0], wheels.N[0], wheels.r_m[0], CH, train,
                             P, c_loc)
    z = q[6:10]
    delta = (wheels.N[0] * u[wheels.dofs[0]]).sum(axis=1) - c_loc * P + wheels.r_m[0] - z
    np.testing.assert_allclose(delta, (P / 2 / zhai_chen_coefficient(0.46)) ** (2 / 3), rtol=1e-10)
    np.testing.assert_allclose(F, P, rtol=1e-12)
    assert np.all(delta > 7e-5) and np.all(delta < 8e-5)      # about 0.074 mm under 109 kN


def test_stiff_hertz_contact_converges_to_the_bonded_ttb2d_reference():
    """C_H = 1e12 N/m^1.5 per wheel: displacement and moment within 1e-3 of TTB-2D's bonded run
    (measured 5e-5, 7e-5), shear within 1e-3 (3e-4), peak |acceleration| within 1.5e-2 (7.5e-3:
    the element-passing line of bonded wheels is gone)."""
    ref = json.loads(REFERENCE.read_text())["results"]["bridge"]
    r = run(1e12)
    assert abs(r.bridge.shear_N.max() / ref["Shear_max_N"] - 1) <= 1e-3
    assert abs(np.abs(r.bridge.accel_m_s2).max() / ref["Acc_absmax_mps2"] - 1) <= 1.5e-2
    for ours, key in ((r.bridge.disp_m.min(), "U_min_m"), (r.bridge.bending_moment_Nm.max(), "BM_max_Nm"),
                      (r.sections[0].disp_m.min(), None)):
        if key:
            assert abs(ours / ref[key] - 1) <= 1e-3
    assert abs(r.sections[0].bending_moment_Nm.max() / ref["sections"]["BM_max_Nm"] - 1) <= 1e-3


def test_hertz_starts_in_equilibrium_and_stays_near_the_static_load():
    r = run()
    F = r.vehicles[0].contact_force_N
    np.testing.assert_allclose(F[0], r.vehicles[0].static_wheel_load_N, rtol=1e-12)
    assert np.abs(F / r.vehicles[0].static_wheel_load_N - 1).max() < 0.05
    assert r.separation_events() == [] and not r.contact_lost
    assert 1 <= r.active_set_passes_max <= 10                 # Newton iterations per step


def test_a_deep_dip_makes_the_wheel_separate_and_land_again(tmp_path):
    x = np.arange(0, 200, 0.01)
    dip = -0.012 * np.exp(-np.minimum(((x - 40.0) / 0.3) ** 2, 50.0))
    path = tmp_path / "dip.csv"
    np.savetxt(path, np.column_stack([x, dip]), delimiter=",", header="x_m,r_m", comments="")
    sc = Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 160},
                             "bridge": {"length_m": 20}, "irregularity": {"file": str(path)},
                             "solver": {"contact": "hertz", "max_frequency_hz": 1000}})
    r = simulate(sc)
    events = r.separation_events()
    assert events, "the wheel should leave the rail over the dip"
    for e in events:
        assert e["end_s"] < r.t_s[-1] and e["end_s"] >= e["start_s"]   # ... and land again
        assert 35.0 < e["x_m"] < 48.0                      # around the dip (bogie pitch unloads)
    F = r.vehicles[0].contact_force_N
    assert F.min() == 0.0 and F.max() > 1.3 * r.vehicles[0].static_wheel_load_N.max()  # impact
    assert r.summary()["separation_events"] == events


def test_hertz_options_are_validated():
    with pytest.raises(ScenarioError, match=r"solver.contact.*Did you mean 'hertz'"):
        Scenario.from_dict({**BASE, "solver": {"contact": "hertzian"}})
    with pytest.raises(ScenarioError, match=r"hertz_coefficient_N_m1_5: got -1"):
        Scenario.from_dict({**BASE, "solver": {"contact": "hertz", "hertz_coefficient_N_m1_5": -1.0}})


def _defect_case(defect, contact="hertz"):
    return simulate(Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 120}, "bridge": {"length_m": 12},
        "geometry": {"approach_length_m": 20, "after_length_m": 3},
        "track": {"defects": [defect]}, "solver": {"contact": contact, "max_frequency_hz": 1000}}))


def test_defect_shapes():
    from ttbsense.damage.rail_wheel import DippedJoint, Step, WheelFlat

    x = np.linspace(-2, 2, 4001)
    h, _, _ = DippedJoint(0.0, angle_rad=0.01, half_length_m=0.3).shape(x)
    assert h.min() == pytest.approx(-0.003, rel=1e-9) and h[0] == 0 and h[-1] == 0
    h, h1, _ = Step(0.0, height_m=0.002, ramp_m=0.05).shape(x)
    assert h[0] == 0 and h[-1] == pytest.approx(0.002) and np.all(np.diff(h) >= 0)
    np.testing.assert_allclose(np.gradient(h, x), h1, atol=2e-3 * h1.max())
    flat = WheelFlat(length_m=0.06, wheel_radius_m=0.46)
    assert flat.depth_m == pytest.approx(0.06**2 / (16 * 0.46))
    s = np.linspace(0, 3 * 2 * np.pi * 0.46, 200001)
    h, _, _ = flat.shape(s)
    assert h.min() == pytest.approx(-flat.depth_m, rel=1e-6)
    assert (np.diff((h < 0).astype(int)) == 1).sum() == 3          # once per turn, 3 turns


def test_wheel_flat_impacts_repeat_once_per_turn_and_never_pull():
    r = _defect_case({"type": "wheel_flat", "vehicle": 0, "wheel": 0, "length_m": 0.06})
    F = r.vehicles[0].contact_force_N[:, 0]
    assert F.min() >= 0.0 and F.max() > 2 * r.vehicles[0].static_wheel_load_N[0]
    peaks = r.t_s[1:-1][(F[1:-1] > 2 * F[0]) & (F[1:-1] >= F[:-2]) & (F[1:-1] >= F[2:])]
    turn = 2 * np.pi * 0.46 / (120 / 3.6)
    starts = peaks[np.concatenate([[True], np.diff(peaks) > 0.5 * turn])]
    np.testing.assert_allclose(np.diff(starts), turn, rtol=0.05)
    bonded = _defect_case({"type": "wheel_flat", "vehicle": 0, "wheel": 0, "length_m": 0.06}, "bonded")
    assert bonded.vehicles[0].contact_force_N[:, 0].min() < 0          # bonded wheels pull the rail


def test_bad_defects():
    with pytest.raises(ScenarioError, match=r"track.defects\[0\].type.*Did you mean 'step'"):
        Scenario.from_dict({**BASE, "track": {"defects": [{"type": "stepp", "x_from_bridge_m": 0}]}})
    with pytest.raises(ScenarioError, match=r"length_m: got -1"):
        Scenario.from_dict({**BASE, "track": {"defects": [{"type": "wheel_flat", "length_m": -1}]}})


@pytest.mark.slow
def test_impact_force_over_a_dip_converges_with_the_time_step(tmp_path):
    x = np.arange(0, 200, 0.005)
    dip = -0.012 * np.exp(-np.minimum(((x - 40.0) / 0.3) ** 2, 50.0))
    path = tmp_path / "dip.csv"
    np.savetxt(path, np.column_stack([x, dip]), delimiter=",", header="x_m,r_m", comments="")
    peaks = []
    for f_max in (1000, 2000, 4000):
        r = simulate(Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 160},
                                         "bridge": {"length_m": 20}, "irregularity": {"file": str(path)},
                                         "solver": {"contact": "hertz", "max_frequency_hz": f_max}}))
        peaks.append(r.vehicles[0].contact_force_N.max())
    d1, d2 = abs(peaks[1] - peaks[0]), abs(peaks[2] - peaks[1])
    assert d2 < d1 and d2 < 0.05 * peaks[2], peaks


def _axle_box_lines(contact, per_sleeper):
    v = 120 / 3.6
    r = simulate(Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 120}, "bridge": {"length_m": 12},
        "geometry": {"approach_length_m": 30, "after_length_m": 3, "rail_elements_per_sleeper": per_sleeper},
        "solver": {"contact": contact, "max_frequency_hz": 1000}}))
    t, a = r.t_s, r.vehicles[0].wheel_accel_m_s2[:, 0]
    on = (t > 0.3) & (t < 0.9)                             # on the plain approach track
    x = a[on] - a[on].mean()
    spec = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    f = np.fft.rfftfreq(len(x), t[1] - t[0])

    def line(f0):
        k = np.argmin(np.abs(f - f0))
        return spec[max(k - 2, 0):k + 3].max()

    return line(v / 0.6), line(v / (0.6 / per_sleeper))


def test_axle_box_spectrum_shows_sleeper_passing_not_element_passing():
    """Smooth track: the sleeper-passing line v/0.6 m dominates and does not depend on the rail
    mesh; the element-passing line stays below 10 % of it (bonded wheels: 42 %)."""
    s2, e2 = _axle_box_lines("hertz", 2)
    s4, e4 = _axle_box_lines("hertz", 4)
    assert abs(s4 / s2 - 1) < 0.05
    assert e2 < 0.1 * s2 and e4 < 0.1 * s4
    sb, eb = _axle_box_lines("bonded", 2)
    assert eb > 0.3 * sb


def _dip_profile(path, depth_m, x_m, half_width_m=0.3):
    x = np.arange(0, 100, 0.005)
    r = -depth_m * np.exp(-np.minimum(((x - x_m) / half_width_m) ** 2, 50.0))
    np.savetxt(path, np.column_stack([x, r]), delimiter=",", header="x_m,r_m", comments="")
    return str(path)


def _energy_terms(model, raw):
    """Discrete energy terms of a Hertzian crossing (all infrastructure DOFs recorded), each as
    its change since t = 0 (J).

    Average-acceleration Newmark satisfies, for each linear subsystem M ẍ + C ẋ + K x = f_n with
    the forces f_n it was given, ΔE = Σ ½(f_n + f_{n+1})·Δx − Σ (Δt/4)(ẋ_n + ẋ_{n+1})ᵀC(ẋ_n + ẋ_{n+1})
    exactly (E = ½ẋᵀMẋ + ½xᵀKx). Vehicle (with its wheels; gravity as potential −fᵀq): work of the
    contact forces on the wheels; infrastructure: work of the same forces at the moving contact
    points. The contact itself stores V = (2/5)C_H⟨δ⟩₊^{5/2} (+ ½cF² in the rail element); the
    energy fed in at constant speed (wheel rolling over the sloped rail and irregularity) is the
    part of the contact work that does not change δ."""
    from ttbsense.solver.hertz import wheel_vehicle_matrices

    infra, W = model.infrastructure, raw.wheels
    M, C, K, f, wi = wheel_vehicle_matrices(model.train)
    nt, dt = len(raw.t_s), raw.dt_s
    q, qd = np.zeros((nt, len(f))), np.zeros((nt, len(f)))
    keep = np.setdiff1d(np.arange(len(f)), wi)
    q[:, keep], qd[:, keep], q[:, wi], qd[:, wi] = raw.q, raw.qd, raw.wheel_disp_m, raw.wheel_vel_m_s

    def cum(x):
        return np.concatenate([[0.0], np.cumsum(x)])

    def quad(A, x, y):
        return np.einsum("ti,ti->t", x, (A @ y.T).T)

    F = -raw.contact_force_N                                  # on the wheel, up = compression
    z, u, v = raw.wheel_disp_m, raw.u, raw.v
    e = {"E_vehicle": 0.5 * quad(M, qd, qd) + 0.5 * quad(K, q, q) - q @ f,
         "D_vehicle": cum(dt / 4 * quad(C, qd[1:] + qd[:-1], qd[1:] + qd[:-1])),
         "W_wheels": cum((0.5 * (F[1:] + F[:-1]) * np.diff(z, axis=0)).sum(1)),
         "E_infra": 0.5 * quad(infra.mass, v, v) + 0.5 * quad(infra.stiffness, u, u),
         "D_infra": cum(dt / 4 * quad(infra.damping, v[1:] + v[:-1], v[1:] + v[:-1]))}

    def Nu(a, b):                          # rail under the wheels at step a, displacements at b
        return (W.N[a] * u[b[:, None, None], W.dofs[a]]).sum(-1)

    n0, n1 = np.arange(nt - 1), np.arange(1, nt)
    e["W_rail"] = cum((-0.5 * (F[:-1] * (Nu(n0, n1) - Nu(n0, n0)) + F[1:] * (Nu(n1, n1) - Nu(n1, n0)))).sum(1))
    CH = 2 * zhai_chen_coefficient(0.46)                     # the axle's two wheels
    c = local_compliance(infra, W)
    delta = Nu(np.arange(nt), np.arange(nt)) + W.r_m - z - c * F
    e["V_contact"] = (0.4 * CH * np.maximum(delta, 0.0) ** 2.5 + 0.5 * c * F**2).sum(1)
    e["W_rolling"] = cum((0.5 * (F[1:] + F[:-1]) * np.diff(W.r_m, axis=0)
                          + 0.5 * F[:-1] * (Nu(n1, n1) - Nu(n0, n1)) + 0.5 * F[1:] * (Nu(n1, n0) - Nu(n0, n0))
                          - 0.5 * F[1:] * F[:-1] * np.diff(c, axis=0)).sum(1))
    for k in ("E_vehicle", "E_infra", "V_contact"):
        e[k] = e[k] - e[k][0]
    e["F"], e["delta"] = F, delta
    return e


def test_energy_balance_over_a_separation_event(tmp_path):
    """A quarter car with an undamped suspension (body 9.3 t, wheel 1.8 t) at 160 km/h over a
    6 mm dip leaves the rail and lands again on the damped track.

    Discrete identities (average-acceleration Newmark, exact up to round-off; tolerance 1e-8 of the
    energy the contact exchanges, measured ~1e-11): the vehicle's energy changes by the work of the
    contact forces on the wheel, the infrastructure's by the work of the same forces at the moving
    contact point minus its damping; during flight both are constant. Physical balance (converges
    as Δt²: the trapezoid work of F over δ against the Hertz potential): vehicle + infrastructure +
    contact energy + dissipation = work fed in by rolling at constant speed; measured residual
    10.8 J and 3.2 J of 2198 J at f_max = 2000 and 4000 Hz (26 J at 1000 Hz).
    """
    path = _dip_profile(tmp_path / "dip.csv", 0.006, 15.0)
    residual = {}
    for f_max in (2000, 4000):
        sc = Scenario.from_dict({
            "train": {"sprung_mass": {"body_mass_kg": 9300, "stiffness_N_m": 1.2e6, "wheel_mass_kg": 1800},
                      "speed_km_h": 160},
            "bridge": {"length_m": 6}, "geometry": {"approach_length_m": 20, "after_length_m": 3},
            "irregularity": {"file": path}, "solver": {"contact": "hertz", "max_frequency_hz": f_max}})
        model = build(sc)
        from ttbsense.solver import simulate as integrate_crossing

        raw = integrate_crossing(model.infrastructure, model.train, model.profile, sc.solver,
                                 np.arange(model.infrastructure.n_dofs))
        e = _energy_terms(model, raw)
        scale = np.abs(e["W_wheels"]).max()
        assert scale > 500.0                                        # ~670 J through the contact
        np.testing.assert_allclose(e["E_vehicle"] + e["D_vehicle"], e["W_wheels"], rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(e["E_infra"] + e["D_infra"], e["W_rail"], rtol=0, atol=1e-8 * scale)
        assert e["D_vehicle"][-1] == 0.0 and e["D_infra"][-1] > 1e3
        flying = np.concatenate([[0], (e["F"][:, 0] <= 0.0).astype(int), [0]])
        edges = np.flatnonzero(np.diff(flying))
        flights = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a > 10]
        assert flights and all(b < len(raw.t_s) - 1 for _, b in flights)   # separates, lands again
        assert sum(b - a for a, b in flights) * raw.dt_s > 0.01
        for a, b in flights:
            assert np.ptp(e["E_vehicle"][a:b]) <= 1e-8 * scale
            assert np.ptp((e["E_infra"] + e["D_infra"])[a:b]) <= 1e-8 * scale
            assert np.all(e["delta"][a:b, 0] <= 0.0)
        total = e["E_vehicle"] + e["D_vehicle"] + e["E_infra"] + e["D_infra"] + e["V_contact"] - e["W_rolling"]
        residual[f_max] = np.abs(total).max() / np.abs(e["W_rolling"]).max()
    assert residual[4000] < 0.005 and residual[2000] / residual[4000] > 2.5, residual


def _resonance_case(tmp_path, CH):
    """Manchester vehicle at 120 km/h on 80 m of plain track whose profile is a multisine with a
    flat r̈ spectrum from 5 to 200 Hz (0.5 mm rms): the axle-box spectrum then shows |z/r| itself."""
    v = 120 / 3.6
    path = tmp_path / "multisine.csv"
    if not path.exists():
        f = np.arange(5.0, 200.0, 0.25)
        phase = np.random.default_rng(3).uniform(0, 2 * np.pi, len(f))
        x = np.arange(0, 200, 0.002)
        r = np.zeros_like(x)
        for fk, pk in zip(f, phase):
            r += (10.0 / fk) ** 2 * np.cos(2 * np.pi * fk * x / v + pk)
        np.savetxt(path, np.column_stack([x, 0.5e-3 * r / r.std()]), delimiter=",", header="x_m,r_m",
                   comments="")
    return Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 120}, "bridge": {"length_m": 12},
        "geometry": {"approach_length_m": 80, "after_length_m": 3}, "irregularity": {"file": str(path)},
        "solver": {"contact": "hertz", "hertz_coefficient_N_m1_5": CH}})


def _axle_box_peak_hz(result, band=(12.0, 120.0)):
    veh, lay = result.vehicles[0], result.infrastructure.layout
    t, a = result.t_s, veh.wheel_accel_m_s2[:, 0]
    on = (t > 0.3) & (veh.wheel_x_m[:, 0] < lay.bridge_start_m - 2.0)     # plain track
    x = a[on] - a[on].mean()
    S = np.convolve(np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2, np.ones(7) / 7, "same")
    f = np.fft.rfftfreq(len(x), t[1] - t[0])
    k = np.flatnonzero((f > band[0]) & (f < band[1]))[np.argmax(S[(f > band[0]) & (f < band[1])])]
    return f[k] + 0.5 * (f[1] - f[0]) * (S[k - 1] - S[k + 1]) / (S[k - 1] - 2 * S[k] + S[k + 1])


def _predicted_resonance_hz(model, CH):
    """(static estimate, dynamic prediction) of the wheel-on-track resonance [Hz].

    Static: k_eff = (1/k_track + 1/k_H)⁻¹ with the track's point stiffness at the wheel from a
    static solve of the FE model and k_H = (3/2)(2C_H)^(2/3)P^(1/3) (the axle's two wheels in parallel); f = √((k_eff + k_p)/m_w)/2π.
    Dynamic: the track's receptance α(ω) at the wheel by harmonic solves (K − ω²M + iωC)x = N,
    contact k_c = (1/k_H + α)⁻¹; the peak of |z/r| = |k_c/(k_c + k_p + iωc_p − m_wω²)|
    (the bogie held still by its inertia); α carries the rail, sleeper and ballast masses."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    infra, veh = model.infrastructure, model.train.vehicles[0]
    lay = infra.layout
    x0 = 0.5 * (lay.train_start_m + lay.bridge_start_m)
    d, N = infra.running.probe(np.array([[x0]]), 0)
    d, N = d[0, 0], N[0, 0]
    b = np.zeros(infra.n_dofs)
    b[d] = N
    fix = sp.diags(infra.fixed.astype(float))
    k_track = 1.0 / (N @ spla.spsolve((infra.stiffness + fix).tocsc(), b)[d])
    P = static_wheel_loads_N(veh)[0]
    k_H = 1.5 * (2 * CH) ** (2 / 3) * P ** (1 / 3)        # the axle: two wheels of C_H in parallel
    mw, kp, cp = veh.wheelset_mass_kg[0], veh.primary_stiffness_N_m[0], veh.primary_damping_Ns_m[0]
    f_static = np.sqrt((1 / (1 / k_track + 1 / k_H) + kp) / mw) / (2 * np.pi)
    f = np.arange(10.0, 50.0, 0.1)
    w = 2 * np.pi * f
    alpha = np.array([N @ spla.spsolve((infra.stiffness - wk**2 * infra.mass + 1j * wk * infra.damping
                                        + fix).tocsc(), b.astype(complex))[d] for wk in w])
    kc = 1 / (1 / k_H + alpha)
    return f_static, f[np.argmax(np.abs(kc / (kc + kp + 1j * w * cp - mw * w**2)))]


def test_linearised_contact_resonance_appears_in_the_axle_box_spectrum(tmp_path):
    """The wheel on the track stiffness in series with the linearised Hertz spring of the axle,
    k_H = (3/2)(2C_H)^(2/3)P^(1/3): predicted 31.1 Hz (Zhai/Chen C_H per wheel; track 9.65e7 N/m,
    k_H 2.22e9 N/m), measured 30.6 Hz; with C_H × 0.005 (k_H 6.5e7 N/m) predicted 23.3 Hz,
    measured 22.6 Hz. The static estimate √((k_eff + k_p)/m_w) (36.4 Hz, 24.0 Hz) lies above: the
    rail, sleepers and ballast near the wheel move with it (~600 kg with the stiff contact, less
    when the soft contact isolates them). One wheel's C_H for the whole axle (k_H / 2^(2/3))
    moves the peak by under 1 % (k_H ≫ k_track), too little to test; × 0.005 moves it by 26 %."""
    peaks, predictions = [], []
    for CH in (zhai_chen_coefficient(0.46), 0.005 * zhai_chen_coefficient(0.46)):
        sc = _resonance_case(tmp_path, CH)
        r = simulate(sc, observe_sensors=False)
        assert r.separation_events() == []
        f_static, f_dynamic = _predicted_resonance_hz(build(sc), CH)
        peaks.append(_axle_box_peak_hz(r))
        predictions.append(f_dynamic)
        assert abs(peaks[-1] / f_dynamic - 1) < 0.05, (peaks[-1], f_dynamic)
        assert 0.8 * f_static < peaks[-1] < 1.02 * f_static, (peaks[-1], f_static)
    assert peaks[1] < 0.8 * peaks[0]                          # the softer contact lowers it ...
    assert abs((peaks[1] / peaks[0]) / (predictions[1] / predictions[0]) - 1) < 0.05   # ... as predicted


def _hanging_case(contact, gap=None, CH=None, **extra):
    hs = [] if gap is None else [{"from_bridge": -3, "count": 3, "gap_m": gap}]
    return Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 120},
                               "track": {"preset": "Zhai2004", "hanging_sleepers": hs},
                               "bridge": {"length_m": 24.0}, "output": {"sections_m": [12.0]},
                               "solver": {"contact": contact, "hertz_coefficient_N_m1_5": CH}, **extra})


@lru_cache(maxsize=None)
def run_hanging(contact="hertz", gap=None, CH=None):
    return simulate(_hanging_case(contact, gap, CH))


def _bridge_figures(r):
    return np.array([r.bridge.disp_m.min(), r.bridge.bending_moment_Nm.max(), r.sections[0].disp_m.min()])


def test_hertz_with_zero_gap_hanging_sleepers_matches_the_healthy_track():
    """Gap 0: the same track except that the three supports cannot pull (measured 4e-4)."""
    healthy, zero = run_hanging(), run_hanging(gap=0.0)
    np.testing.assert_allclose(_bridge_figures(zero), _bridge_figures(healthy), rtol=1e-3)
    np.testing.assert_allclose(zero.vehicles[0].contact_force_N, healthy.vehicles[0].contact_force_N,
                               rtol=0, atol=0.01 * 1.09e5)
    hanging = [s for s in zero.sleepers if s.hanging]
    assert len(hanging) == 3
    for s in hanging:
        assert s.force_N.min() >= -1e-6 and s.in_contact.any() and not s.in_contact.all()
    assert 1 <= zero.active_set_passes_max <= 20            # Newton iterations over the passes


def test_hertz_with_a_large_gap_equals_the_removed_support_model():
    never, removed = run_hanging(gap=1.0), run_hanging(gap="inf")
    assert not any(s.in_contact.any() for s in never.sleepers if s.hanging)
    np.testing.assert_allclose(_bridge_figures(never), _bridge_figures(removed), rtol=1e-8)
    np.testing.assert_allclose(never.vehicles[0].contact_force_N, removed.vehicles[0].contact_force_N,
                               rtol=0, atol=1e-8 * 1.1e5)


@pytest.mark.parametrize("gap", [0.0, 0.001, 0.002])
def test_stiff_hertz_contact_with_hanging_sleepers_matches_bonded(gap):
    """C_H = 1e13 N/m^1.5 (k_H ≈ 3e10 N/m, 300 × the track): bridge figures within 1e-3 of the
    bonded solver (measured ≤ 1e-4), the support forces of the hanging sleepers and their
    neighbours within 1 % (measured ≤ 0.2 %: the Hertzian model alone carries the rail's
    in-element compliance under the wheel); the supports open and close at the same steps except
    where they only graze (|force| < 1e-3 of the peak in both; measured < 10 N of 30 kN)."""
    hertz, bonded = run_hanging("hertz", gap, 1e13), run_hanging("bonded", gap)
    np.testing.assert_allclose(_bridge_figures(hertz), _bridge_figures(bonded), rtol=1e-3)
    for h, b in zip(hertz.sleepers, bonded.sleepers):
        assert h.from_bridge == b.from_bridge
        assert abs(h.force_N.max() / b.force_N.max() - 1) < 0.01
        differ = h.in_contact != b.in_contact
        assert np.all(np.abs(h.force_N[differ]) < 1e-3 * h.force_N.max())
        assert np.all(np.abs(b.force_N[differ]) < 1e-3 * b.force_N.max())
    assert hertz.separation_events() == []


def test_hertz_static_state_closes_a_hanging_sleeper_under_the_wheel():
    """A hanging sleeper under the leading wheel at t = 0 starts closed and carries what the
    bonded static state gives it; the wheels start at their static loads."""
    def start(contact):
        r = simulate(Scenario.from_dict({
            "train": {"preset": "Manchester_x1", "speed_km_h": 120}, "bridge": {"length_m": 24.0},
            "track": {"preset": "Zhai2004", "hanging_sleepers": [{"x_from_bridge_m": [-24.0], "gap_m": 0.0002}]},
            "irregularity": {"psd": "smooth"}, "solver": {"contact": contact}}))
        return r, [s for s in r.sleepers if s.hanging][0]

    (r, s), (_, sb) = start("hertz"), start("bonded")
    assert s.in_contact[0] and s.force_N[0] > 1e3
    assert s.force_N[0] == pytest.approx(sb.force_N[0], rel=1e-9)
    np.testing.assert_allclose(r.vehicles[0].contact_force_N[0], r.vehicles[0].static_wheel_load_N, rtol=1e-12)


def test_hertz_hanging_sleepers_without_the_stored_columns_agree(monkeypatch):
    """Long trains skip the stored A₀⁻¹ columns and solve twice per step; both paths agree."""
    import ttbsense.solver.crossing as coupled

    stored = simulate(_hanging_case("hertz", 0.001))
    monkeypatch.setattr(coupled, "Z_CORRECTION_COST_RATIO", 0.0)
    solved = simulate(_hanging_case("hertz", 0.001))
    np.testing.assert_allclose(solved.bridge.disp_m, stored.bridge.disp_m, rtol=0, atol=1e-9 * 3.5e-5)
    np.testing.assert_allclose(solved.vehicles[0].contact_force_N, stored.vehicles[0].contact_force_N,
                               rtol=0, atol=1e-7 * 1.1e5)
    for a, b in zip(solved.sleepers, stored.sleepers):
        np.testing.assert_array_equal(a.in_contact, b.in_contact)


def test_hertz_crossings_of_one_infrastructure_share_the_operators_and_equal_separate_runs(monkeypatch):
    """Two Hertzian crossings (different speeds) and a bonded one of one infrastructure with
    hanging sleepers, run with one operator cache: one factorisation serves all three, and each
    crossing equals its separate run bit for bit."""
    import ttbsense.solver as solver
    import ttbsense.solver.crossing as coupled

    scenarios = [_hanging_case("hertz", 0.001),
                 _hanging_case("hertz", 0.001, train={"preset": "Manchester_x1", "speed_km_h": 90}),
                 _hanging_case("bonded", 0.001)]

    def crossing(sc, infra=None, cache=None):
        model = build(sc, infra)
        infra = model.infrastructure
        return infra, solver.simulate(infra, model.train, model.profile, sc.solver,
                                       infra.bridge.dof_w, cache=cache)

    separate = [crossing(sc)[1] for sc in scenarios]
    built = []
    original = coupled.shared_operators
    monkeypatch.setattr(coupled, "shared_operators", lambda *a, **k: built.append(1) or original(*a, **k))
    cache, infra, factorised = {}, None, []
    for sc, alone in zip(scenarios, separate):
        infra, shared = crossing(sc, infra, cache)
        factorised.append(len(built))
        for name in ("u", "a", "contact_force_N", "wheel_accel_m_s2", "support_force_N", "support_closed"):
            np.testing.assert_array_equal(getattr(shared, name), getattr(alone, name), err_msg=name)
    assert factorised == [1, 1, 1]                  # by the first Hertzian crossing, then reused
    assert [k[0] for k in cache if isinstance(k, tuple)] == ["operators"]
    assert separate[1].t_s.size != separate[0].t_s.size and separate[1].dt_s == separate[0].dt_s
    assert separate[0].support_closed.any() and not separate[0].support_closed.all()
