"""Bridge damage: zone stiffness loss, Sinha crack, support deterioration, added mass."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from ttbsense.errors import ScenarioError
from ttbsense.scenario import Scenario
from ttbsense.simulation import build, simulate

BEAM = {"youngs_modulus_Pa": 3.5e10, "second_moment_m4": 1.3901, "mass_kg_m": 18358, "damping_ratio": 0.0}


def bridge_case(damage=(), length=48.0, supports="simply_supported", **extra):
    data = {"train": {"preset": "Manchester_x1", "speed_km_h": 120},
            "bridge": {"length_m": length, "supports": supports, "damage": list(damage)}}
    data.update(extra)
    return Scenario.from_dict(data)


def frequencies(sc, n=3):
    return build(sc).infrastructure.bridge_frequencies_hz[:n]


def test_whole_span_stiffness_loss_scales_frequencies_by_sqrt_factor():
    healthy = frequencies(bridge_case())
    for factor in (0.9, 0.7):
        damaged = frequencies(bridge_case([{"type": "stiffness_loss", "x_start_m": 0, "x_end_m": 48,
                                            "factor": factor}]))
        np.testing.assert_allclose(damaged / healthy, np.sqrt(factor), rtol=1e-3)


def test_whole_span_added_mass_scales_frequencies():
    healthy = frequencies(bridge_case())
    mu = 69000.0
    damaged = frequencies(bridge_case([{"type": "added_mass", "x_start_m": 0, "x_end_m": 48,
                                        "mass_kg_m": 0.21 * mu}]))
    np.testing.assert_allclose(damaged / healthy, np.sqrt(1 / 1.21), rtol=1e-3)


def test_zone_ends_become_mesh_nodes():
    infra = build(bridge_case([{"type": "stiffness_loss", "x_start_m": 10.05, "x_end_m": 13.37,
                                "factor": 0.8}])).infrastructure
    local = infra.bridge.node_x_m - infra.layout.bridge_start_m
    assert np.abs(local - 10.05).min() < 1e-9 and np.abs(local - 13.37).min() < 1e-9
    EI = infra.bridge.EI_ends_Nm2[:, 0]
    mid = 0.5 * (local[:-1] + local[1:])
    inside = (mid > 10.05) & (mid < 13.37)
    np.testing.assert_allclose(EI[inside], 0.8 * 35e9 * 51.3)
    np.testing.assert_allclose(EI[~inside], 35e9 * 51.3)


def _unit_load_deflection(L, EI_of, x_load, x_obs, breaks):
    """δ(x_obs) under a unit load at x_load on a simply supported stepped beam: ∫ M m / EI dx."""
    def M(x, a):
        return (L - a) * x / L if x <= a else a * (L - x) / L
    pts = sorted({*breaks, x_load, x_obs})
    return quad(lambda x: M(x, x_load) * M(x, x_obs) / EI_of(x), 0, L, points=pts, limit=200)[0]


def test_local_stiffness_loss_matches_stepped_beam_closed_form():
    """Quasi-static midspan deflection under a moving force vs the unit-load integral (0.5 %)."""
    L, zone, factor = 20.0, (6.0, 10.0), 0.6
    sc = Scenario.from_dict({
        "train": {"sprung_mass": {"body_mass_kg": 10000, "stiffness_N_m": 1e7}, "speed_m_s": 20},
        "track": {"preset": "none"},
        "bridge": {"length_m": L, "overrides": BEAM,
                   "damage": [{"type": "stiffness_loss", "x_start_m": zone[0], "x_end_m": zone[1],
                               "factor": factor}]},
        "geometry": {"approach_length_m": 0, "after_length_m": 0, "bridge_element_length_m": 0.5},
        "solver": {"interaction": False, "max_frequency_hz": 100},
        "output": {"sections_m": [L / 2]},
    })
    r = simulate(sc)
    EI0 = BEAM["youngs_modulus_Pa"] * BEAM["second_moment_m4"]
    EI_of = lambda x: EI0 * (factor if zone[0] < x < zone[1] else 1.0)  # noqa: E731
    P = r.vehicles[0].static_wheel_load_N[0]
    x_load = r.vehicles[0].wheel_x_m[:, 0] - r.infrastructure.layout.bridge_start_m
    on = (x_load > 0) & (x_load < L)
    expected = np.array([-P * _unit_load_deflection(L, EI_of, xl, L / 2, zone) for xl in x_load[on]])
    ours = r.sections[0].static_disp_m[on]
    assert np.abs(ours - expected).max() <= 5e-3 * np.abs(expected).max()
    healthy = -P * _unit_load_deflection(L, lambda x: EI0, L / 2, L / 2, ())
    assert expected.min() < healthy * 1.05                      # the loss is felt (deeper sag)


def test_crack_of_zero_depth_is_the_healthy_bridge():
    crack = [{"type": "crack", "x_m": 20.0, "depth_ratio": 0.0, "section_depth_m": 2.5}]
    np.testing.assert_allclose(frequencies(bridge_case(crack), 5), frequencies(bridge_case(), 5), rtol=1e-6)
    a, b = simulate(bridge_case(crack, output={"sections_m": [24.0]})), simulate(bridge_case(output={"sections_m": [24.0]}))
    u, v = a.sections[0].disp_m, b.sections[0].disp_m
    assert np.abs(u - v).max() <= 1e-4 * np.abs(v).max()


def test_crack_lowers_stiffness_locally_as_sinha():
    d = 2.5
    infra = build(bridge_case([{"type": "crack", "x_m": 20.0, "depth_ratio": 0.4,
                                "section_depth_m": d}])).infrastructure
    local = infra.bridge.node_x_m - infra.layout.bridge_start_m
    EI0 = 35e9 * 51.3
    at = np.argmin(np.abs(local - 20.0))
    assert abs(local[at] - 20.0) < 1e-9
    np.testing.assert_allclose(infra.bridge.EI_ends_Nm2[at, 0] / EI0, 0.6**3, rtol=1e-12)
    for x in (20 - 1.5 * d, 20 + 1.5 * d):                      # recovery ends are nodes at EI0
        assert np.abs(local - x).min() < 1e-9
    f_crack = frequencies(bridge_case([{"type": "crack", "x_m": 24.0, "depth_ratio": 0.4,
                                        "section_depth_m": d}]))
    assert f_crack[0] < frequencies(bridge_case())[0]


def test_released_inner_support_gives_the_long_span():
    two_span = [{"x_m": 0}, {"x_m": 24.0, "vertical": 5e9}, {"x_m": 48.0}]
    released = bridge_case([{"type": "support", "support": 1, "vertical_factor": 0.0}], supports=two_span)
    np.testing.assert_allclose(frequencies(released), frequencies(bridge_case()), rtol=1e-6)
    scoured = frequencies(bridge_case([{"type": "support", "support": 1, "vertical_factor": 0.1}],
                                      supports=two_span))
    intact = frequencies(bridge_case(supports=two_span))
    assert frequencies(released)[0] < scoured[0] < intact[0]


def test_rigid_support_needs_its_stiffness_for_a_factor():
    with pytest.raises(ScenarioError, match=r"support 1 is rigid"):
        build(bridge_case([{"type": "support", "support": 1, "vertical_factor": 0.5}]))
    scour = bridge_case([{"type": "support", "support": 1, "vertical_stiffness_N_m": 1e9}])
    assert frequencies(scour)[0] < frequencies(bridge_case())[0]


@pytest.mark.parametrize("damage, match", [
    ({"type": "stiffness_loss", "x_start_m": 40, "x_end_m": 60, "factor": 0.8}, r"bridge.damage\[0\].x_start_m/x_end_m"),
    ({"type": "stiffness_loss", "x_start_m": 4, "x_end_m": 6, "factor": 0.0}, r"bridge.damage\[0\].factor: got 0"),
    ({"type": "stiffness_loss", "x_start_m": 4, "x_end_m": 6, "factor": 1.2}, r"factor: got 1.2.*0 < factor <= 1"),
    ({"type": "crack", "x_m": 10, "depth_ratio": 1.0, "section_depth_m": 2}, r"depth_ratio: got 1.0"),
    ({"type": "support", "support": 7, "vertical_factor": 0.5}, r"bridge.damage\[0\].support: got 7"),
    ({"type": "cracks", "x_m": 10}, r"bridge.damage\[0\].type.*Did you mean 'crack'"),
    ({"type": "crack", "x_m": 10, "depth": 0.2, "section_depth_m": 2}, r"unknown key 'depth'"),
])
def test_invalid_damage_names_the_field(damage, match):
    with pytest.raises(ScenarioError, match=match):
        bridge_case([damage])


def test_zone_edges_move_free_nodes_and_keep_the_band():
    """A stiffness-loss zone off the grid moves a free (mid-sleeper) node to each edge: the model
    keeps its DOF count and its bandwidth 6; sleeper and support nodes stay where they are."""
    from ttbsense.solver.crossing import infrastructure_operators
    from ttbsense.solver.newmark import newmark_constants, scheme

    nm = newmark_constants(*scheme("average_acceleration"), 1e-3)
    healthy = build(bridge_case()).infrastructure
    damaged = build(bridge_case([{"type": "stiffness_loss", "x_start_m": 12.45, "x_end_m": 14.5,
                                  "factor": 0.7}])).infrastructure
    assert damaged.n_dofs == healthy.n_dofs
    local = damaged.bridge.node_x_m - damaged.layout.bridge_start_m
    assert np.abs(local - 12.45).min() < 1e-9 and np.abs(local - 14.5).min() < 1e-9
    sleepers = damaged.dof_x_m[damaged.sleeper_support_dofs[:, 1]]   # deck nodes under sleepers
    assert np.array_equal(sleepers, healthy.dof_x_m[healthy.sleeper_support_dofs[:, 1]])
    for infra in (healthy, damaged):
        assert infrastructure_operators(infra, nm).fac.bandwidth == 6
    # two edges in one element: the second has no free node left and is inserted
    tight = build(bridge_case([{"type": "stiffness_loss", "x_start_m": 12.32, "x_end_m": 12.38,
                                "factor": 0.7}])).infrastructure
    local = tight.bridge.node_x_m - tight.layout.bridge_start_m
    assert tight.n_dofs == healthy.n_dofs + 2
    assert np.abs(local - 12.32).min() < 1e-9 and np.abs(local - 12.38).min() < 1e-9


def test_zone_edges_leave_off_grid_supports_on_their_nodes():
    """Supports attach to the node nearest their position (L/3 = 16 m on a 0.3 m grid: 15.9 m);
    a zone edge next to such a node moves the other end of the element, so a zone that changes
    nothing (factor 1) keeps the supports and the frequencies of the healthy bridge."""
    healthy = build(bridge_case(supports="continuous_3")).infrastructure
    for start, end in ((15.7, 18.7), (20.0, 32.2)):
        infra = build(bridge_case([{"type": "stiffness_loss", "x_start_m": start, "x_end_m": end,
                                    "factor": 1.0}], supports="continuous_3")).infrastructure
        assert [s.x_m for s in infra.supports] == [s.x_m for s in healthy.supports]
        np.testing.assert_allclose(infra.bridge_frequencies_hz[:3], healthy.bridge_frequencies_hz[:3],
                                   rtol=1e-3)
