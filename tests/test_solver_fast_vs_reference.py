"""The fast solver (one banded factorisation + per-step Schur correction) against the
TTB-2D-style solver that assembles and LU-factorises the whole coupled system every step.
Same equations, independent linear algebra: agreement to 1e-9 of the peak."""

from __future__ import annotations

import numpy as np
import pytest

from ttbsense.scenario import Scenario
from ttbsense.simulation import build, simulate
from ttbsense.solver.reference import simulate_reference

STEPS = 150


def short_case(**solver):
    return Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 160},
        "bridge": {"length_m": 12},
        "irregularity": {"psd": "FRA4", "seed": 3},
        "geometry": {"approach_length_m": 6, "after_length_m": 3},
        "solver": {"max_frequency_hz": 400, **solver},
    })


@pytest.mark.parametrize("solver", [{}, {"interaction": False}, {"newmark": "damped"},
                                    {"ttb2d_compat": True}, "second solve"])
def test_fast_solver_equals_full_reassembly(solver, monkeypatch):
    """Each option, and the second solve per step that replaces the stored-column correction
    when that costs more (long trains)."""
    if solver == "second solve":
        import ttbsense.solver.crossing as coupled

        monkeypatch.setattr(coupled, "Z_CORRECTION_COST_RATIO", 0.0)
        solver = {}
    sc = short_case(**solver)
    fast = simulate(sc)
    model = build(sc)
    ref = simulate_reference(model.infrastructure, model.train, model.profile, sc.solver, steps=STEPS)
    w = fast.bridge.disp_m[:, :STEPS]
    scale = np.abs(ref["bridge_disp_m"]).max()
    assert np.abs(w - ref["bridge_disp_m"]).max() <= 1e-9 * scale
    q = fast.vehicles[0].disp[:STEPS]
    assert np.abs(q - ref["vehicle_disp"]).max() <= 1e-9 * np.abs(ref["vehicle_disp"]).max()


def test_fast_solver_equals_reassembly_on_reduced_track_entry():
    """Wheels entering a pinned rail end (reduced track): off-track wheels, fixed rail DOFs."""
    sc = Scenario.from_dict({
        "train": {"preset": "Manchester_x1", "speed_km_h": 160},
        "bridge": {"length_m": 12},
        "geometry": {"approach_length_m": 6, "after_length_m": 3, "reduced_track": True},
        "solver": {"max_frequency_hz": 400},
    })
    fast = simulate(sc)
    model = build(sc)
    ref = simulate_reference(model.infrastructure, model.train, model.profile, sc.solver, steps=400)
    q = fast.vehicles[0].disp[:400]
    assert np.abs(q - ref["vehicle_disp"]).max() <= 1e-9 * np.abs(ref["vehicle_disp"]).max()
