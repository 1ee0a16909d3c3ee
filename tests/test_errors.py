"""Bad input gives a clear error naming the field, the value and what is allowed."""

from __future__ import annotations

import numpy as np
import pytest

from ttbsense.errors import ScenarioError
from ttbsense.scenario import Scenario, load_scenario
from ttbsense.simulation import simulate
from ttbsense.solver.crossing import SolverDivergenceError

BASE = {"train": {"preset": "Manchester_x1", "speed_km_h": 120}}


def scenario(**sections):
    data = {k: dict(v) for k, v in BASE.items()}
    for key, value in sections.items():
        data.setdefault(key, {}).update(value)
    return Scenario.from_dict(data)


def raises(match, **sections):
    with pytest.raises(ScenarioError, match=match):
        scenario(**sections)


def test_unknown_vehicle_suggests_closest():
    with pytest.raises(ScenarioError, match=r"train.vehicles.*'Manchester_Benchmrk'.*Did you mean 'Manchester_Benchmark'"):
        Scenario.from_dict({"train": {"vehicles": ["Manchester_Benchmrk"], "speed_km_h": 100}})


def test_unknown_preset_and_keys_suggest_closest():
    with pytest.raises(ScenarioError, match=r"train.preset.*Did you mean 'ICE3_8car'"):
        Scenario.from_dict({"train": {"preset": "ICE3_8cars", "speed_km_h": 100}})
    raises(r"solver: unknown key 'max_frequency'.*Did you mean 'max_frequency_hz'", solver={"max_frequency": 1})
    raises(r"track.overrides: unknown key 'pad_stifness_N_m'.*Did you mean 'pad_stiffness_N_m'",
           track={"overrides": {"pad_stifness_N_m": 1e8}})
    raises(r"irregularity.psd.*Did you mean 'FRA6'", irregularity={"psd": "FRA7"})
    raises(r"solver.newmark.*Did you mean 'damped'", solver={"newmark": "dampd"})
    raises(r"bridge.supports.*Did you mean 'simply_supported'", bridge={"supports": "simply_suported"})


def test_negative_stiffness_names_the_field():
    raises(r"pad_stiffness_N_m.*-1.*> 0", track={"overrides": {"pad_stiffness_N_m": -1.0}})
    with pytest.raises(ScenarioError, match=r"primary_stiffness_N_m: got -5"):
        Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 100,
                                      "overrides": {"primary_stiffness_N_m": -5.0}}})
    raises(r"bridge.supports\[0\].vertical.*-3", bridge={"supports": [{"x_m": 0, "vertical": -3}]})


def test_support_outside_the_bridge():
    raises(r"bridge.supports\[1\].x_m.*60.*0 <= x_m <= 50", bridge={"supports": [
        {"x_m": 0}, {"x_m": 60}]})


def test_zero_speed():
    with pytest.raises(ScenarioError, match=r"train.speed.*0.*> 0"):
        Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 0}})


def test_dt_too_coarse_for_the_requested_frequency():
    sc = scenario(solver={"dt_s": 0.002, "max_frequency_hz": 500})
    with pytest.raises(ScenarioError, match=r"solver.dt_s: got 0.002.*<= 0.001.*500 Hz"):
        simulate(sc)


def test_missing_and_invalid_scenario_files(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[train\n")
    with pytest.raises(ScenarioError, match="invalid TOML"):
        load_scenario(bad)
    typo = tmp_path / "typo.toml"
    typo.write_text('[trian]\npreset = "Manchester_x1"\n')
    with pytest.raises(ScenarioError, match=r"unknown key 'trian'.*Did you mean 'train'"):
        load_scenario(typo)


def test_section_outside_the_bridge():
    raises(r"output.sections_m\[0\].*80", output={"sections_m": [80.0]})


def test_divergence_is_reported_not_returned():
    """A track ×1e4 stiffer than Zhai's is unstable with average acceleration at 1 ms."""
    sc = scenario(track={"overrides": {"pad_stiffness_N_m": 6.5e11, "bridge_ballast_stiffness_N_m": 1.3775e12}},
                  bridge={"length_m": 12.0}, geometry={"approach_length_m": 6, "after_length_m": 6})
    with pytest.raises(SolverDivergenceError, match="newmark = 'damped'"):
        simulate(sc)


def test_divergence_reports_the_earliest_failure():
    """Moving forces have prescribed contact forces, so a non-finite track + bridge state is
    reported on its own; when the forces blew up first, their step is reported."""
    from ttbsense.settings import SolverSettings
    from ttbsense.solver.crossing import check_divergence

    t = np.arange(8) * 1e-3
    loads = np.array([-1e5])
    force = np.full((8, 1), -1e5)
    u = np.zeros((8, 3))
    u[5, 1] = np.nan
    with pytest.raises(SolverDivergenceError, match=r"non-finite at t = 0.0050 s \(step 5\)"):
        check_divergence(force, u, loads, t, SolverSettings())
    force[2, 0] = -1e9
    with pytest.raises(SolverDivergenceError, match=r"step 2\): contact force"):
        check_divergence(force, u, loads, t, SolverSettings())
    check_divergence(np.full((8, 1), -1e5), np.zeros((8, 3)), loads, t, SolverSettings())
