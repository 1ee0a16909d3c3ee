"""Issue 19: physics fidelity (TTB-2D's Rayleigh modes in compat mode, ...)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from ttbsense.scenario import Scenario
from ttbsense.simulation import build, simulate

SPRINGS = [{"x_m": 0, "vertical": 5e9, "rotational": "free"},
           {"x_m": 50, "vertical": 5e9, "rotational": "free"}]
PARTLY_RIGID = [{"x_m": 0, "vertical": "rigid", "rotational": "free"},
                {"x_m": 50, "vertical": 5e9, "rotational": "free"}]


def _bare_bridge(compat, supports):
    """The example bridge without track (the model is the bridge beam alone), moving forces."""
    return Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 120}, "track": {"preset": "none"},
        "bridge": {"preset": "Xia2003_50m", "length_m": 50, "supports": supports},
        "geometry": {"after_length_m": 40}, "irregularity": {"psd": "smooth"},
        "solver": {"interaction": False, "ttb2d_compat": compat}})


def _ttb2d_rayleigh(K, M, fixed, xi):
    """TTB-2D §5.3–5.4 step by step on the assembled bridge: rigid DOFs get 1e8 on the diagonal
    of M and K, the generalised eigenproblem is solved (scipy, dense), the lowest (number of
    fixed DOFs) eigenvalues are dropped, r = max(0, 2 − fixed) "rigid modes" are skipped and
    α = 2ξω_aω_b/(ω_a + ω_b), β = 2ξ/(ω_a + ω_b) at the next two."""
    K, M = K.copy(), M.copy()
    for d in np.flatnonzero(fixed):
        K[d, :] = K[:, d] = M[d, :] = M[:, d] = 0.0
        K[d, d] = M[d, d] = 1e8
    n_fixed = int(fixed.sum())
    omega = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))[n_fixed:]
    r = max(0, 2 - n_fixed)
    wa, wb = omega[r], omega[r + 1]
    return 2 * xi * wa * wb / (wa + wb), 2 * xi / (wa + wb), omega


def _modal_damping(K, M, C, fixed):
    free = ~fixed
    lam, phi = scipy.linalg.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)])
    Cf = C[np.ix_(free, free)]
    w = np.sqrt(lam)
    return w, np.einsum("ik,ij,jk->k", phi, Cf, phi) / (2 * w)


@pytest.mark.parametrize("supports, modes", [(SPRINGS, (3, 4)), (PARTLY_RIGID, (2, 3))])
def test_ttb2d_compat_fits_the_bridge_damping_at_ttb2d_modes(supports, modes):
    """Elastic supports alone: TTB-2D fits ξ = 1 % at modes 3 and 4 (mode 1, the bounce on the
    springs, gets 3.67 %); one rigid DOF: modes 2 and 3. The default fits modes 1 and 2. α and β
    within 1e-6 of TTB-2D's procedure, the assembled C = αM + βK to 1e-6, modal ratios to 1e-6."""
    xi = 0.01
    for compat in (True, False):
        infra = build(_bare_bridge(compat, supports)).infrastructure
        K, M, C = (a.toarray() for a in (infra.stiffness, infra.mass, infra.damping))
        alpha, beta, _ = _ttb2d_rayleigh(K, M, infra.fixed, xi)
        w, ratio = _modal_damping(K, M, C, infra.fixed)
        if compat:
            np.testing.assert_allclose(infra.bridge_rayleigh, (alpha, beta), rtol=1e-6)
            np.testing.assert_allclose(C, alpha * M + beta * K, rtol=0, atol=1e-6 * np.abs(C).max())
            np.testing.assert_allclose(ratio[[m - 1 for m in modes]], xi, rtol=1e-6)
            np.testing.assert_allclose(ratio, alpha / (2 * w) + beta * w / 2, rtol=1e-6)
        else:
            np.testing.assert_allclose(ratio[:2], xi, rtol=1e-6)
        if supports is SPRINGS and compat:
            assert ratio[0] == pytest.approx(0.0367, abs=1e-4)


@lru_cache(maxsize=None)
def _free_decay(compat):
    """Modal coordinate of mode 1 (bounce on the springs) after the train has left the bridge:
    q₁(t) = φ₁ᵀM u(t) from the recorded bridge DOFs (the whole model here)."""
    sc = _bare_bridge(compat, SPRINGS)
    r = simulate(sc, observe_sensors=False)
    infra = r.infrastructure
    K, M = infra.stiffness.toarray(), infra.mass.toarray()
    lam, phi = scipy.linalg.eigh(K, M)
    u = np.zeros((infra.n_dofs, r.n_steps))
    u[infra.bridge.dof_w] = r.bridge.disp_m
    u[infra.bridge.dof_theta] = r.bridge.rotation_rad
    off = r.vehicles[0].wheel_x_m.min(axis=1) > infra.layout.bridge_start_m + r.bridge.x_m[-1] + 1.0
    q = phi[:, 0] @ M @ u[:, off]
    return r.t_s[off] - r.t_s[off][0], q, np.sqrt(lam[0])


def test_ttb2d_compat_free_vibration_decays_at_ttb2d_damping_ratio():
    """After the train leaves, mode 1 rings down freely: a least-squares fit of
    e^(−ξω₁t)(a cos ω_d t + b sin ω_d t) gives ξ₁ = 3.67 % in compat mode (TTB-2D's α/(2ω₁) + βω₁/2
    from modes 3 and 4, derived independently above) and 1 % by default, within 0.1 %."""
    for compat in (True, False):
        t, q, w1 = _free_decay(compat)
        assert t[-1] > 1.0                                     # over 3 periods of 3.03 Hz

        def model(t, s, wd, a, b):
            return np.exp(-s * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))

        p, _ = scipy.optimize.curve_fit(model, t, q, p0=(0.02 * w1, w1, q[0], 0.0))
        fitted_xi = p[0] / np.hypot(p[0], p[1])                # σ = ξω, ω_d = ω√(1 − ξ²)
        if compat:
            infra = build(_bare_bridge(True, SPRINGS)).infrastructure
            alpha, beta, _ = _ttb2d_rayleigh(infra.stiffness.toarray(), infra.mass.toarray(), infra.fixed, 0.01)
            expected = alpha / (2 * w1) + beta * w1 / 2
            assert expected == pytest.approx(0.0367, abs=1e-4)
        else:
            expected = 0.01
        assert abs(fitted_xi / expected - 1) < 1e-3, (compat, fitted_xi, expected)


def _layered_track_receptance(track, rail_rayleigh, omega):
    """Point receptance [m/N] of an infinite Euler–Bernoulli rail on a continuous layered support.

    Per rail seat: pad k_P* = k_P + iωc_P on the sleeper m_S, which rests on the ballast
    k_B* over the ballast mass m_B on the sub-ballast k_F* to the ground:
    K_seat = k_P*·K_S/(k_P* + K_S), K_S = −ω²m_S + k_B*·K_M/(k_B* + K_M), K_M = −ω²m_B + k_F*.
    Smeared: k(ω) = K_seat/s per metre. The rail (EI, μ, Rayleigh C = α_rM + β_rK):
    EI*·w'''' + (k − ω²μ + iωα_rμ)·w = F·δ(x) with EI* = EI(1 + iωβ_r), so by Fourier
    w(0)/F = (1/2π)∫dξ/(EI*ξ⁴ + k') = 1/(2√2·EI*·a³), a = (k'/EI*)^(1/4) (principal root:
    Im k' > 0 keeps the poles off the real axis)."""
    t, w = track, omega
    kp = t.pad_stiffness_N_m + 1j * w * t.pad_damping_Ns_m
    kb = t.ballast_stiffness_N_m + 1j * w * t.ballast_damping_Ns_m
    kf = t.subballast_stiffness_N_m + 1j * w * t.subballast_damping_Ns_m
    K_M = -w**2 * t.ballast_mass_kg + kf
    K_S = -w**2 * t.sleeper_mass_kg + kb * K_M / (kb + K_M)
    K_seat = kp * K_S / (kp + K_S)
    alpha_r, beta_r = rail_rayleigh
    EI = t.rail_EI_Nm2 * (1 + 1j * w * beta_r)
    k = K_seat / t.sleeper_spacing_m - t.rail_mass_kg_m * w**2 + 1j * w * alpha_r * t.rail_mass_kg_m
    return 1 / (2 * np.sqrt(2) * EI * ((k / EI) ** 0.25) ** 3)


def _fe_bay_receptance(preset, omega):
    """FE point receptance of the plain track 86 m from its end and from the bridge, averaged
    over a sleeper bay (trapezoid at 0, s/4, s/2, 3s/4 from a sleeper; the last mirrors s/4)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from ttbsense.catalog.tracks import TRACKS

    model = build(Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 120}, "track": {"preset": preset},
        "bridge": {"length_m": 12}, "geometry": {"approach_length_m": 150, "after_length_m": 3}}))
    infra = model.infrastructure
    s = TRACKS[preset].sleeper_spacing_m
    x0 = round(0.5 * infra.layout.bridge_start_m / s) * s
    d, N = infra.running.probe(np.array([[x0, x0 + s / 4, x0 + s / 2]]), 0)
    d, N = d[0], N[0]
    b = np.zeros((infra.n_dofs, 3), complex)
    for j in range(3):
        b[d[j], j] = N[j]
    fix = sp.diags(infra.fixed.astype(float))
    out = []
    for w in omega:
        x = spla.splu((infra.stiffness - w**2 * infra.mass + 1j * w * infra.damping + fix).tocsc()).solve(b)
        a = [N[j] @ x[d[j], j] for j in range(3)]
        out.append((a[0] + 2 * a[1] + a[2]) / 4)
    return np.array(out), infra


@pytest.mark.parametrize("preset", ["Zhai2004_two_rail", "Zhai2004"])
def test_track_point_receptance_matches_the_infinite_beam_on_the_layered_support(preset):
    """10–400 Hz: the FE track's receptance averaged over a sleeper bay against the closed form
    of the rail on the smeared layered support (per-seat dynamic stiffness / sleeper spacing),
    complex, within 1 % (measured 0.32 % for the two-rail preset; at a sleeper alone |α| is
    1.2 % off at 400 Hz, where the discrete support begins to show). The two-rail preset's
    static point stiffness is 2^(3/4) = 1.68 × TTB-2D's (1.63e8 against 9.67e7 N/m)."""
    from ttbsense.catalog.tracks import TRACKS

    omega = 2 * np.pi * np.geomspace(10.0, 400.0, 30)
    fe, infra = _fe_bay_receptance(preset, omega)
    closed = _layered_track_receptance(TRACKS[preset], infra.rail_rayleigh, omega)
    err = np.abs(fe / closed - 1)
    assert err.max() < 0.01, (preset, err.max())
    static = 1 / abs(_layered_track_receptance(TRACKS[preset], infra.rail_rayleigh, np.array([1e-3]))[0])
    if preset == "Zhai2004_two_rail":
        assert static == pytest.approx(1.63e8, rel=5e-3)
        compat = 1 / abs(_layered_track_receptance(TRACKS["Zhai2004"], infra.rail_rayleigh, np.array([1e-3]))[0])
        assert static / compat == pytest.approx(2 ** 0.75, rel=1e-3)
        assert compat == pytest.approx(9.67e7, rel=5e-3)


def test_two_rail_preset_doubles_every_per_rail_seat_value():
    from ttbsense.catalog.tracks import TRACKS

    ttb, two = TRACKS["Zhai2004"], TRACKS["Zhai2004_two_rail"]
    for f in ("pad_stiffness_N_m", "pad_damping_Ns_m", "ballast_mass_kg", "ballast_stiffness_N_m",
              "ballast_damping_Ns_m", "subballast_stiffness_N_m", "subballast_damping_Ns_m",
              "bridge_ballast_mass_kg", "bridge_ballast_stiffness_N_m", "bridge_ballast_damping_Ns_m"):
        assert getattr(two, f) == pytest.approx(2 * getattr(ttb, f), rel=1e-12), f
    for f in ("rail_second_moment_m4", "rail_mass_kg_m", "sleeper_mass_kg", "sleeper_spacing_m"):
        assert getattr(two, f) == getattr(ttb, f), f
    assert "two-rail" in two.source and "TTB-2D-compatible" in ttb.source


def test_support_law_a_fast_approaching_sleeper_with_an_open_gap_carries_nothing():
    """The kernel's set rule: closed only where p > 0 and k·p + c·ṗ > 0. Ballast k = 1.38e8 N/m,
    c = 5.88e4 N s/m, gap 1 mm, Newmark a1 = 2/Δt at Δt = 1 ms. A sleeper 0.01 mm short of the
    ballast approaching at 0.5 m/s has k·p + c·ṗ = −1378 + 29400 N > 0 (the old rule closed it:
    a force at a distance); it stays open until p > 0; at p > 0 while receding fast the force
    would pull, so it opens."""
    from ttbsense.solver.kernels import support_update

    k, c, g, a1 = np.array([1.3775e8]), np.array([5.88e4]), np.array([1e-3]), 2 / 1e-3

    def update(p, pdot, closed):
        hTu = np.array([-g[0] - p])                 # p = −(hᵀu + g)
        hB = np.array([pdot + a1 * hTu[0]])         # ṗ = hᵀB̂ − a1·hᵀu
        state = np.array([closed])
        support_update(hTu, hB, k, c, g, a1, state, np.zeros(1, np.int64))
        return bool(state[0])

    assert not update(-1e-5, 0.5, False)            # open gap, fast approach: no contact
    assert not update(-1e-5, 0.5, True)             # ... and a closed one opens
    assert update(1e-6, 0.5, False)                 # touching and pushing: contact
    assert update(1e-6, 0.0, False)
    assert not update(1e-6, -0.01, True)            # touching but k·p + c·ṗ < 0: opens
    assert not update(-1e-6, 0.0, False)


@lru_cache(maxsize=None)
def _hanging(contact, gap=0.0015):
    return simulate(Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 160},
        "track": {"preset": "Zhai2004", "hanging_sleepers": [{"from_bridge": -4, "count": 3, "gap_m": gap}]},
        "bridge": {"length_m": 12.0}, "geometry": {"approach_length_m": 20, "after_length_m": 3},
        "solver": {"contact": contact}}), observe_sensors=False)


@pytest.mark.parametrize("contact", ["bonded", "hertz"])
def test_hanging_sleepers_carry_force_only_while_touching(contact):
    """Every step of every hanging sleeper: a support force only where p = −opening > 0, zero
    force while open; the sleepers do close and open again (160 km/h, 1.5 mm gaps)."""
    r = _hanging(contact)
    hanging = [s for s in r.sleepers if s.hanging]
    assert len(hanging) == 3
    for s in hanging:
        assert s.in_contact.any() and not s.in_contact.all()
        assert np.all(s.opening_m[s.in_contact] < 0.0)             # touching: p > 0
        assert np.all(s.force_N[s.in_contact] > 0.0)               # ... and pushing
        assert np.all(s.force_N[~s.in_contact] == 0.0)
        assert s.opening_m.max() > 1e-4                            # lifted well off the ballast


def test_sleeper_opening_equals_sleeper_minus_ballast_displacement():
    """`SleeperResponse.opening_m` against the sleeper and ballast DOFs of a run that records the
    whole model (bit-identical run): u_sleeper − u_ballast + gap, exactly; in the summary, the
    labels and the recording's extremes alike."""
    from ttbsense.solver import simulate as integrate_crossing

    r = _hanging("bonded")
    infra = r.infrastructure
    sc = r.scenario
    raw = integrate_crossing(infra, build(sc, infra).train, build(sc, infra).profile, sc.solver,
                             np.arange(infra.n_dofs))
    first = infra.layout.n_approach_sleepers
    for s in r.sleepers:
        sleeper, below = infra.sleeper_support_dofs[s.from_bridge + first]
        expected = raw.u[:, sleeper] - raw.u[:, below] + s.gap_m
        np.testing.assert_array_equal(s.opening_m, expected)
    summary, labels = r.summary(), r.labels()
    for j, s in enumerate(r.sleepers):
        assert summary["sleepers"][j]["opening_min_m"] == s.opening_m.min()
        assert labels["sleeper_opening_max_m"][j] == s.opening_m.max()
        assert labels["monitored_sleepers_from_bridge"][j] == s.from_bridge
    hung = [h for h in summary["hanging_sleepers"]]
    assert len(hung) == 3 and all(h["opening_min_m"] < 0 < h["opening_max_m"] for h in hung)


def test_recording_carries_each_monitored_sleepers_opening_and_force(tmp_path):
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    from ttbsense.writers.rerun import write_recording

    r = _hanging("bonded")
    path = write_recording(r, tmp_path / "hanging.rrd")
    paths = {str(chunk.entity_path) for chunk in RrdReader(str(path)).stream()}
    for s in r.sleepers:
        assert {f"/sleepers/{s.from_bridge}/opening", f"/sleepers/{s.from_bridge}/force"} <= paths


def test_positions_on_the_bridge_are_checked_against_the_snapped_length():
    """length_m = 50 with 0.3 m elements is a 50.1 m model bridge: a damage zone or section
    ending at 50.1 m is on it, one at 50.2 m is not (the message names the model's length)."""
    from ttbsense.errors import ScenarioError

    def scenario(x_end, section=25.0, **bridge):
        return Scenario.from_dict({
            "train": {"preset": "Manchester_x1", "speed_km_h": 120},
            "bridge": {"length_m": 50, "damage": [{"type": "stiffness_loss", "x_start_m": 49.0,
                                                   "x_end_m": x_end, "factor": 0.8}], **bridge},
            "output": {"sections_m": [section]}})

    sc = scenario(50.1, section=50.1)
    assert sc.model_bridge_length_m == pytest.approx(50.1, rel=1e-12)
    assert build(sc).layout.bridge_length_m == sc.model_bridge_length_m
    with pytest.raises(ScenarioError, match=r"x_end_m.*50\.1 m \(the model bridge: length_m = 50 snapped"):
        scenario(50.2)
    with pytest.raises(ScenarioError, match=r"sections_m\[0\].*0 … 50\.1 m"):
        scenario(50.0, section=50.2)
    free = Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 120},
                               "track": {"preset": "none"}, "bridge": {"length_m": 50}})
    assert free.model_bridge_length_m == 50.0
