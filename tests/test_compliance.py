"""Windowed A₀⁻¹ columns (`ttbsense.linalg.compliance`): against a dense inverse of A₀."""

from __future__ import annotations

import numpy as np
import pytest

from ttbsense.scenario import Scenario
from ttbsense.simulation import build
from ttbsense.linalg.compliance import WINDOW_TOLERANCE, subtract_columns4
from ttbsense.solver.crossing import shared_operators
from ttbsense.solver.newmark import newmark_constants, scheme


@pytest.fixture(scope="module")
def operators():
    sc = Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 120},
                             "bridge": {"length_m": 12},
                             "geometry": {"approach_length_m": 12, "after_length_m": 12}})
    infra = build(sc).infrastructure
    nm = newmark_constants(*scheme("average_acceleration"), 1e-3)
    shared = shared_operators(infra, nm)
    fac = shared.ops.fac
    A0 = (infra.stiffness + nm[0] * infra.mass + nm[1] * infra.damping).toarray()
    A0[infra.fixed, infra.fixed] = 1.0
    Z = np.linalg.inv(A0[np.ix_(fac.perm, fac.perm)])          # permuted ordering
    return shared, Z


def test_columns_and_windows_match_the_dense_inverse(operators):
    shared, Z = operators
    z, cols = shared.z, shared.ops.run_cols
    assert np.abs(z.rows - Z[:, cols].T).max() <= 1e-9 * np.abs(Z).max()
    for c, dof in enumerate(cols):
        col = np.abs(Z[:, dof])
        outside = np.r_[col[:z.lo[c]], col[z.hi[c]:]]
        # the dense inverse carries its own rounding, so allow 100 ε beyond the cut
        assert outside.max(initial=0.0) <= 100 * WINDOW_TOLERANCE * col.max()
        assert col[z.lo[c]] > 0.1 * WINDOW_TOLERANCE * col.max()


def test_windows_are_local_off_the_bridge(operators):
    """The mass term localises a rail load: approach columns span a small part of the model."""
    shared, _ = operators
    z, n = shared.z, len(shared.z.index)
    lengths = z.hi - z.lo
    assert np.median(lengths) < 0.5 * n
    assert lengths.min() < 0.25 * n


def test_subtract_columns4_equals_the_dense_update(operators):
    shared, Z = operators
    z, cols = shared.z, shared.ops.run_cols
    rng = np.random.default_rng(1)
    c = np.array([10, 11, 12, 13], np.int64)
    coef = rng.normal(size=4) * 1e5
    y = rng.normal(size=len(z.index)) * 1e-3
    expected = y - Z[:, cols[c]] @ coef
    subtract_columns4(y, coef, z.rows, z.lo, z.hi, c)
    scale = np.abs(Z[:, cols[c]] @ coef).max()
    assert np.abs(y - expected).max() <= 1e-12 * scale + 1e-15
