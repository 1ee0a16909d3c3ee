"""Hanging sleepers: unilateral sleeper supports with a gap, solved by active set each step."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from ttbsense.errors import ScenarioError
from ttbsense.scenario import Scenario
from ttbsense.simulation import simulate


def case(hanging=(), **extra):
    data = {"train": {"preset": "Manchester_x1", "speed_km_h": 120},
            "track": {"preset": "Zhai2004", "hanging_sleepers": [dict(h) for h in hanging]},
            "bridge": {"length_m": 24.0}, "output": {"sections_m": [12.0]}}
    data.update(extra)
    return Scenario.from_dict(data)


@lru_cache(maxsize=None)
def run(gap=None, first=-3, count=3):
    hs = () if gap is None else ({"from_bridge": first, "count": count, "gap_m": gap},)
    return simulate(case(hs))


def bridge_figures(r):
    return np.array([r.bridge.disp_m.min(), r.bridge.bending_moment_Nm.max(), r.sections[0].disp_m.min()])


def test_zero_gap_matches_the_healthy_track_but_releases_tension():
    healthy, zero = run(), run(0.0)
    np.testing.assert_allclose(bridge_figures(zero), bridge_figures(healthy), rtol=1e-3)
    # the unilateral support never pulls; the same sleepers' linear ballast does (ahead/behind bogies)
    for s in zero.sleepers:
        if s.hanging:
            assert s.force_N.min() >= -1e-6
    linear = simulate(case(output={"sections_m": [12.0], "sleepers_from_bridge": [-3, -2, -1]}))
    assert min(s.force_N.min() for s in linear.sleepers) < -100.0   # healthy ballast in tension
    assert not np.all([s.in_contact.all() for s in zero.sleepers if s.hanging])


def test_large_gap_equals_the_removed_support_linear_model():
    never, removed = run(1.0), run("inf")
    assert not any(s.in_contact.any() for s in never.sleepers if s.hanging)
    # Same equations; the two static solves differ in the last bit and the wheels passing the
    # unsupported sleepers amplify that round-off, to ~1e-9 of the response.
    a, b = bridge_figures(never), bridge_figures(removed)
    np.testing.assert_allclose(a, b, rtol=1e-8)
    np.testing.assert_allclose(never.vehicles[0].contact_force_N, removed.vehicles[0].contact_force_N,
                               rtol=0, atol=1e-8 * 1.1e5)


def test_intermediate_gap_closes_under_the_wheels_and_loads_the_neighbours():
    healthy, hanging = run(), run(0.001)
    for s in hanging.sleepers:
        if s.hanging:
            assert s.in_contact.any() and not s.in_contact.all()      # the state changes
            t = s.contact_times_s(hanging.t_s)
            assert t is not None and t[0] < t[1]
    peak = {s.from_bridge: s.force_N.max() for s in hanging.sleepers}
    ref = {s.from_bridge: s.force_N.max() for s in simulate(case(({"from_bridge": -3, "count": 3,
                                                                   "gap_m": 0.0},))).sleepers}
    assert peak[-4] > 1.1 * ref[-4] and peak[0] > 1.1 * ref[0]          # neighbours carry more
    assert max(peak[k] for k in (-3, -2, -1)) < min(ref[k] for k in (-3, -2, -1))
    assert hanging.bridge.disp_m.min() < healthy.bridge.disp_m.min()     # softer track, more sag


def test_active_set_converges_in_a_few_passes_and_reports_its_cap():
    for gap in (0.0, 0.0005, 0.001, 0.002):
        assert 1 <= run(gap).active_set_passes_max <= 4


def test_static_state_closes_a_sleeper_under_the_wheel():
    """A hanging sleeper under the leading wheel at t = 0 starts closed and compressed."""
    r = simulate(case(({"x_from_bridge_m": [-24.0], "gap_m": 0.0002},)))
    s = [s for s in r.sleepers if s.hanging][0]
    assert s.in_contact[0] and s.force_N[0] > 1e3
    F0 = r.vehicles[0].contact_force_N[0]
    np.testing.assert_allclose(F0, r.vehicles[0].static_wheel_load_N, rtol=0.05)


def test_hanging_sleepers_on_the_bridge_work_too():
    r = simulate(case(({"from_bridge": 10, "count": 2, "gap_m": 0.001},)))
    assert all(s.in_contact.any() for s in r.sleepers if s.hanging)


@pytest.mark.parametrize("hanging, match", [
    ({"from_bridge": -3, "gap_m": -0.001}, r"gap_m: got -0.001"),
    ({"from_bridge": -3000, "gap_m": 0.001}, r"hanging_sleepers\[0\].from_bridge/count: sleeper -3000 .* outside the track"),
    ({"from_bridge": -3, "gap_m": 0.001, "stiffness_factor": 0}, r"stiffness_factor: got 0"),
    ({"gap_m": 0.001}, r"exactly one of from_bridge"),
    ({"from_bridge": -3, "gap": 0.001}, r"unknown key 'gap'.*Did you mean 'gap_m'"),
])
def test_invalid_hanging_sleepers(hanging, match):
    with pytest.raises(ScenarioError, match=match):
        simulate(case((hanging,)))
