"""Probe rows: a nodal field read at a point x along a beam, N(x)·u and its x-derivatives N'(x),
N''(x) (Hermite), or linearly between nodes. The same row places an axle load (`Beam.probes`),
reads the rail under a wheel and is every sensor."""

from __future__ import annotations

import numpy as np

from .beam import Beam
from .elements import hermite


def hermite_weights(beam: Beam, x_m: float, derivative: int = 0) -> tuple[int, np.ndarray]:
    """(element, its 4 Hermite weights) of the FE interpolation at track position x (or of its
    x-derivative)."""
    elem, xi, _ = beam.locate(np.array([x_m]))
    return int(elem[0]), hermite(xi, beam.element_length_m[elem], derivative)[0]


def hermite_at(beam: Beam, x_m: float, w: np.ndarray, theta: np.ndarray,
               derivative: int = 0, weights: tuple | None = None) -> np.ndarray:
    """FE (Hermite) interpolation at track position x of a nodal field given as w, θ (n_nodes, nt),
    or of its x-derivative (``weights``: `hermite_weights` of x, if at hand)."""
    e, N = weights or hermite_weights(beam, x_m, derivative)
    return N[0] * w[e] + N[1] * theta[e] + N[2] * w[e + 1] + N[3] * theta[e + 1]


def linear_at(node_x: np.ndarray, x_m: float, field: np.ndarray) -> np.ndarray:
    """Linear interpolation between nodes of a nodal field (n_nodes, nt) at x (TTB-2D B58)."""
    j = int(np.clip(np.searchsorted(node_x, x_m, side="right") - 1, 0, len(node_x) - 2))
    f = (x_m - node_x[j]) / (node_x[j + 1] - node_x[j])
    return (1 - f) * field[j] + f * field[j + 1]
