"""Parity with TTB-2D itself (GNU Octave runs in tests/reference/, see its README).

Every case runs with ``ttb2d_compat`` (TTB-2D's profile conventions and moving-force start).
Tolerances, as the solver issue asks: summary figures within 0.1 %, time histories within 0.5 %
of their peak. Our contact force is compression-positive and includes −m_w·r̈; TTB-2D's output is
compression-negative without it, so the comparison converts: F_ttb = −F + m_w·r̈.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from ttbsense.scenario import Scenario, load_scenario
from ttbsense.simulation import simulate

REFERENCE = Path(__file__).parent / "reference"
SCENARIOS = Path(__file__).parents[1] / "scenarios"
SUMMARY_RTOL = 1e-3
HISTORY_RTOL = 5e-3

CASES = {
    "S1_smooth": ("ttb2d_smooth.toml", {}),
    "S1_random": ("ttb2d_fra6_reference_profile.toml", {}),
    "S2_noVBI": ("ttb2d_moving_force.toml", {}),
    "S5_noballast": ("ttb2d_smooth.toml", {"track": "Zhai2004_no_ballast_on_bridge"}),
    "S1_smooth_redux1": ("ttb2d_smooth.toml", {"reduced_track": True}),
}
DOFS = ("body_bounce", "bogie1_bounce", "bogie2_bounce", "body_pitch", "bogie1_pitch", "bogie2_pitch")


def scenario(case: str) -> Scenario:
    import dataclasses

    from ttbsense.catalog import get_track

    file, change = CASES[case]
    sc = load_scenario(SCENARIOS / file)
    sc = sc.with_(solver=dataclasses.replace(sc.solver, ttb2d_compat=True))
    if "track" in change:
        sc = sc.with_(track=get_track(change["track"]))
    if "reduced_track" in change:
        sc = sc.with_(geometry=dataclasses.replace(sc.geometry, reduced_track=True))
    return sc


@lru_cache(maxsize=None)
def run(case: str):
    return simulate(scenario(case))


@lru_cache(maxsize=None)
def reference(case: str, name: str) -> np.ndarray:
    return np.genfromtxt(REFERENCE / case / f"{name}.csv.gz", delimiter=",", names=True)


def summary(case: str) -> dict:
    return json.loads((REFERENCE / case / "summary.json").read_text())


def close(ours: float, ref: float, rtol: float = SUMMARY_RTOL, what: str = "", atol: float = 0.0) -> None:
    assert abs(ours - ref) <= rtol * abs(ref) + atol, f"{what}: {ours:.6g} vs TTB-2D {ref:.6g}"


def history(ours: np.ndarray, ref: np.ndarray, what: str, floor: float = 1e-12) -> None:
    """Max error within HISTORY_RTOL of the reference peak (or ``floor`` for a zero signal)."""
    err = np.abs(ours - ref).max()
    peak = np.abs(ref).max()
    assert err <= max(HISTORY_RTOL * peak, floor), f"{what}: max error {err:.4g} vs peak {peak:.4g}"


def ttb_contact_force(r, wheel: int) -> np.ndarray:
    veh = r.vehicles[0]
    mw = r.scenario.vehicles[0].wheelset_mass_kg
    return -veh.contact_force_N[:, wheel] + mw * veh.irregularity_accel_m_s2[:, wheel]


@pytest.mark.parametrize("case", CASES)
def test_sizes_and_time_grid(case):
    r, s = run(case), summary(case)
    assert r.n_steps == s["inputs"]["num_t"] if "num_t" in s["inputs"] else True
    assert r.n_dofs == s["sizes"]["ndof_total_coupled"]
    assert r.n_steps == len(reference(case, "bridge_th"))
    close(r.dt_s, s["inputs"].get("dt_s", r.dt_s), 1e-6, "dt")


@pytest.mark.parametrize("case", CASES)
def test_bridge_summary_figures(case):
    r, b = run(case), summary(case)["results"]["bridge"]
    ours = r.bridge
    close(ours.disp_m.min(), b["U_min_m"], what="U min")
    close(ours.static_disp_m.min(), b["StaticU_min_m"], what="static U min")
    close(ours.bending_moment_Nm.max(), b["BM_max_Nm"], what="BM max")
    close(ours.static_bending_moment_Nm.max(), b["StaticBM_max_Nm"], what="static BM max")
    close(np.abs(ours.accel_m_s2).max(), b["Acc_absmax_mps2"], what="|acc| max")
    close(ours.shear_N.max(), b["Shear_max_N"], what="shear max")
    close(ours.shear_N.min(), b["Shear_min_N"], what="shear min")
    s = r.summary()["bridge"]
    assert abs(s["disp_min_x_m"] - b["U_min_x_m"]) < 1e-6
    assert abs(s["bending_moment_max_x_m"] - b["BM_max_x_m"]) < 1e-6
    assert abs(s["accel_abs_max_x_m"] - b["Acc_absmax_x_m"]) < 1e-6
    sec, ref_sec = r.sections[0], b["sections"]
    close(sec.disp_m.min(), ref_sec["U_min_m"], what="section U min")
    close(sec.static_disp_m.min(), ref_sec["StaticU_min_m"], what="section static U min")
    close(sec.bending_moment_Nm.max(), ref_sec["BM_max_Nm"], what="section BM max")
    close(sec.accel_m_s2.max(), ref_sec["Acc_max_mps2"], what="section acc max")


@pytest.mark.parametrize("case", CASES)
def test_frequencies(case):
    r, f = run(case), summary(case)["frequencies"]
    np.testing.assert_allclose(r.bridge.frequencies_hz[:3], f["beam_only_Hz_B09_first20"][:3], rtol=1e-5)
    np.testing.assert_allclose(r.model_frequencies_hz(3), f["model_track_bridge_Hz_B56_first50"][:3], rtol=1e-5)
    np.testing.assert_allclose(r.vehicles[0].frequencies_hz, f["vehicles_Hz_B08"][0], rtol=1e-6)


@pytest.mark.parametrize("case", CASES)
def test_contact_and_vehicle_summary(case):
    r, res = run(case), summary(case)["results"]
    for wheel, ref in enumerate(res["contact_forces"]):
        F = ttb_contact_force(r, wheel)
        close(F.min(), ref["min_N"], what=f"wheel {wheel + 1} F min")
        close(F.max(), ref["max_N"], what=f"wheel {wheel + 1} F max")
    for j, ref in enumerate(res["vehicle_dofs"]):
        if ref["A_absmax"] > 1e-6:
            close(np.abs(r.vehicles[0].accel[:, j]).max(), ref["A_absmax"], what=f"{ref['dof']} |acc|")
        close(r.vehicles[0].disp[0, j], ref["U0"], 1e-6, f"{ref['dof']} U0", atol=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_time_histories(case):
    r = run(case)
    th = reference(case, "bridge_th")
    sec = r.sections[0]
    history(sec.disp_m, th["U_sec25m_m"], "section U")
    history(sec.static_disp_m, th["Ustatic_sec25m_m"], "section static U")
    history(sec.accel_m_s2, th["A_sec25m_mps2"], "section acceleration")
    history(sec.bending_moment_Nm, th["BM_sec25m_Nm"], "section BM")
    history(sec.shear_N, th["V_sec25m_N"], "section shear")
    np.testing.assert_allclose(r.x_front_m, th["x_front_axle_m"], atol=1e-6)
    cf = reference(case, "contact_forces_th")
    for w in range(4):
        history(ttb_contact_force(r, w), cf[f"F_v1_w{w + 1}_N"], f"contact force wheel {w + 1}")
    disp, acc = reference(case, "vehicle_disp_th"), reference(case, "vehicle_acc_th")
    for j, name in enumerate(DOFS):
        history(r.vehicles[0].disp[:, j], disp[f"v1_{name}"], f"{name} displacement")
        if np.abs(acc[f"v1_{name}"]).max() > 1e-6:
            history(r.vehicles[0].accel[:, j], acc[f"v1_{name}"], f"{name} acceleration")


def test_bridge_envelopes():
    r = run("S1_smooth")
    env = reference("S1_smooth", "bridge_envelope")
    np.testing.assert_allclose(r.bridge.x_m, env["x_m"], atol=1e-9)
    for ours, col in ((r.bridge.disp_m.min(1), "U_min_m"), (r.bridge.bending_moment_Nm.max(1), "BM_max_Nm"),
                      (np.abs(r.bridge.accel_m_s2).max(1), "A_absmax_mps2"), (r.bridge.shear_N.max(1), "V_max_N")):
        history(ours, env[col], f"envelope {col}")


def test_irregularity_under_wheels_matches_ttb2d():
    """With ttb2d_compat the profile under each wheel is TTB-2D's: pchip, backward differences,
    each wheel zeroed at t = 0 (tolerance 1e-9 m; derivatives 0.5 % of peak)."""
    r = run("S1_random")
    ref = reference("S1_random", "wheel_irregularity_th")
    veh = r.vehicles[0]
    for w in range(4):
        np.testing.assert_allclose(veh.wheel_x_m[:, w], ref[f"x_v1_w{w + 1}_m"], atol=1e-6)
        np.testing.assert_allclose(veh.irregularity_m[:, w], ref[f"r_v1_w{w + 1}_m"], atol=1e-9)
        history(veh.irregularity_accel_m_s2[:, w], ref[f"rdd_v1_w{w + 1}_mps2"], "r''")
