"""Element kernels: the Euler–Bernoulli Hermite beam and its shape functions.

One kernel serves the rail and the bridge deck. DOFs per node are (w, θ) with θ = ∂w/∂x;
element DOFs are (w₁, θ₁, w₂, θ₂).
"""

from __future__ import annotations

import numpy as np


def beam_stiffness(EI_Nm2: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """Element stiffness matrices (n_el, 4, 4) = ∫₀ᵃ EI(ξ)·N''ᵀN'' dξ.

    ``EI_Nm2`` is constant per element (n_el,) — EI/a³·[[12, 6a, −12, 6a], …] — or given at both
    element ends (n_el, 2) and varying linearly between them (two-point Gauss, exact).
    """
    a = np.asarray(length_m, float)
    EI = np.asarray(EI_Nm2, float)
    if EI.ndim == 2:
        g = 0.5 / np.sqrt(3.0)
        out = np.zeros((len(a), 4, 4))
        for xi in (0.5 - g, 0.5 + g):
            B = hermite(xi * a, a, 2)
            EIx = EI[:, 0] * (1 - xi) + EI[:, 1] * xi
            out += (0.5 * a * EIx)[:, None, None] * B[:, :, None] * B[:, None, :]
        return out
    a = a[:, None, None]
    EI = np.broadcast_to(EI, a.shape[:1])[:, None, None]
    one = np.ones_like(a)
    k = np.block(
        [
            [12 * one, 6 * a, -12 * one, 6 * a],
            [6 * a, 4 * a**2, -6 * a, 2 * a**2],
            [-12 * one, -6 * a, 12 * one, -6 * a],
            [6 * a, 2 * a**2, -6 * a, 4 * a**2],
        ]
    )
    return EI / a**3 * k


def beam_mass(mu_kg_m: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """Consistent element mass matrices, shape (n_el, 4, 4): μa/420·[[156, 22a, 54, −13a], …]."""
    a = np.asarray(length_m, float)[:, None, None]
    mu = np.broadcast_to(np.asarray(mu_kg_m, float), a.shape[:1])[:, None, None]
    one = np.ones_like(a)
    m = np.block(
        [
            [156 * one, 22 * a, 54 * one, -13 * a],
            [22 * a, 4 * a**2, 13 * a, -3 * a**2],
            [54 * one, 13 * a, 156 * one, -22 * a],
            [-13 * a, -3 * a**2, -22 * a, 4 * a**2],
        ]
    )
    return mu * a / 420 * m


def hermite(xi_m: np.ndarray, length_m: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Hermite shape functions (or their x-derivatives) at local coordinate ξ ∈ [0, a].

    Returns shape (..., 4). N = [(a+2ξ)(a−ξ)²/a³, ξ(a−ξ)²/a², ξ²(3a−2ξ)/a³, −ξ²(a−ξ)/a²].
    """
    x = np.asarray(xi_m, float)
    a = np.broadcast_to(np.asarray(length_m, float), x.shape)
    b = a - x
    a2 = a * a
    a3 = a2 * a
    if derivative == 0:
        cols = ((a + 2 * x) * b * b / a3, x * b * b / a2, x * x * (3 * a - 2 * x) / a3, -(x * x) * b / a2)
    elif derivative == 1:
        six = 6 * x * b / a3
        cols = (-six, 1 - x * (4 * a - 3 * x) / a2, six, -x * (2 * a - 3 * x) / a2)
    elif derivative == 2:
        cols = (12 * x / a3 - 6 / a2, 6 * x / a2 - 4 / a, 6 / a2 - 12 * x / a3, 6 * x / a2 - 2 / a)
    elif derivative == 3:
        one = np.ones_like(x)
        cols = (12 / a**3 * one, 6 / a**2 * one, -12 / a**3 * one, 6 / a**2 * one)
    else:
        raise ValueError(f"derivative: got {derivative}; allowed: 0, 1, 2, 3")
    return np.stack(cols, axis=-1)
