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
