"""Environmental and operational variability, and the label record of a scenario."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ttbsense.environment import temperature_factor
from ttbsense.errors import ScenarioError
from ttbsense.labels import labels
from ttbsense.scenario import Scenario, load_scenario
from ttbsense.simulation import build
from ttbsense.vehicle import static_wheel_loads_N, vehicle_model

SCENARIOS = Path(__file__).parents[1] / "scenarios"


@pytest.mark.parametrize("T, expected", [(30, 0.869), (20, 0.917), (5, 0.995), (0, 1.225), (-10, 1.456)])
def test_freezing_law_values(T, expected):
    """The erf law of the TTB-2D fork (damage_sensors_notes.md A.2a), to the table's 3 digits."""
    assert abs(temperature_factor(T, "freezing") - expected) < 5e-4


def test_linear_law_is_ferguson():
    # E(T) = (29.13 − 0.125 T) GPa: −12.9 % from 0 to 30 °C
    assert abs(temperature_factor(30, "linear") / temperature_factor(0, "linear") - (29.13 - 3.75) / 29.13) < 1e-12
    assert temperature_factor(12.3, "none") == 1.0


def test_temperature_scales_the_bridge_frequencies():
    base = {"train": {"preset": "Manchester_x1", "speed_km_h": 100}}
    warm = Scenario.from_dict({**base, "environment": {"temperature_C": 30, "temperature_law": "linear"}})
    ref = Scenario.from_dict(base)
    f_warm = build(warm).infrastructure.bridge_frequencies_hz[:3]
    f_ref = build(ref).infrastructure.bridge_frequencies_hz[:3]
    factor = temperature_factor(30, "linear") / temperature_factor(20, "linear")
    np.testing.assert_allclose(f_warm / f_ref, math.sqrt(factor), rtol=1e-6)


def test_payload_scales_body_mass_and_inertia_consistently():
    sc = Scenario.from_dict({"train": {"preset": "ICE3_8car", "speed_km_h": 250,
                                       "payload_kg": [0, 4000, 0, 0, 0, 0, 0, 0]}})
    base = Scenario.from_dict({"train": {"preset": "ICE3_8car", "speed_km_h": 250}})
    a, b = sc.vehicles[1], base.vehicles[1]
    assert a.body_mass_kg == b.body_mass_kg + 4000
    assert a.body_pitch_inertia_kg_m2 / b.body_pitch_inertia_kg_m2 == pytest.approx(a.body_mass_kg / b.body_mass_kg)
    dP = static_wheel_loads_N(vehicle_model(a)) - static_wheel_loads_N(vehicle_model(b))
    np.testing.assert_allclose(dP, 4000 * 9.81 / 4, rtol=1e-9)
    assert labels(sc)["payload_kg"][1] == 4000 and labels(sc)["train_mass_kg"] > labels(base)["train_mass_kg"]


def test_bad_environment_and_payload():
    with pytest.raises(ScenarioError, match=r"temperature_law.*Did you mean 'freezing'"):
        Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 100},
                            "environment": {"temperature_law": "freezng"}})
    with pytest.raises(ScenarioError, match=r"environment.temperature_C: got 200"):
        Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 100},
                            "environment": {"temperature_C": 200}})
    with pytest.raises(ScenarioError, match=r"train.payload_kg.*one per vehicle \(8\)"):
        Scenario.from_dict({"train": {"preset": "ICE3_8car", "speed_km_h": 100, "payload_kg": [1, 2]}})


def test_labels_of_the_shipped_damage_scenarios():
    lab = {p.stem: labels(load_scenario(p)) for p in SCENARIOS.glob("*.toml")}
    assert not lab["damage_healthy_reference"]["damaged"]
    assert lab["damage_healthy_reference"]["temperature_C"] == 15
    q = lab["damage_ei_loss_quarter_span"]
    assert q["damage_type"] == "stiffness_loss" and q["damage_location_m"] == 12.5
    assert q["damage_extent_m"] == 2.0 and q["damage_severity"] == pytest.approx(0.2)
    c = lab["damage_crack_midspan"]
    assert c["damage_type"] == "crack" and c["damage_location_m"] == 25.0 and c["damage_severity"] == 0.3
    s = lab["damage_scoured_support_two_span"]
    assert s["damage_type"] == "support" and s["damage_location_m"] == 25.2
    assert s["damage_severity"] == pytest.approx(0.6)
    h = lab["hanging_sleepers_before_bridge"]
    assert h["hanging_sleeper_count"] == 3 and h["hanging_sleeper_gaps_m"] == [0.002] * 3
    np.testing.assert_allclose(h["hanging_sleeper_positions_m"], [-1.8, -1.2, -0.6])
    both = lab["damage_and_hanging_sleepers"]
    assert both["damage_count"] == 2 and both["damage_types"] == "stiffness_loss;crack"
    assert both["hanging_sleeper_count"] == 3 and math.isinf(max(both["hanging_sleeper_gaps_m"]))
    for record in lab.values():                       # flat and typed
        assert all(isinstance(v, (bool, int, float, str, list, type(None))) for v in record.values())
