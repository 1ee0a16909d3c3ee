"""Newmark-β constants and the time grid of a crossing."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ScenarioError
from ..settings import SCHEMES

def scheme(name: str) -> tuple[float, float]:
    """(γ, β) of a named Newmark scheme."""
    from ..errors import unknown_name

    if name not in SCHEMES:
        raise unknown_name("solver.newmark", name, SCHEMES)
    return SCHEMES[name]


def newmark_constants(gamma: float, beta: float, dt_s: float) -> np.ndarray:
    """[a0…a5] with Â = a0·u + a2·v + a3·a and B̂ = a1·u − a4·v − a5·a (total-displacement form).

    a0 = 1/(βΔt²), a1 = γ/(βΔt), a2 = 1/(βΔt), a3 = 1/(2β) − 1, a4 = 1 − γ/β,
    a5 = (1 − γ/(2β))·Δt; then u₊ = K_eff⁻¹(F + M·Â + C·B̂), v₊ = a1·u₊ − B̂, a₊ = a0·u₊ − Â.
    """
    return np.array([
        1 / (beta * dt_s**2), gamma / (beta * dt_s), 1 / (beta * dt_s), 1 / (2 * beta) - 1,
        1 - gamma / beta, (1 - gamma / (2 * beta)) * dt_s,
    ])


def ttb2d_end_time(travel_m: float, speed_m_s: float, tol_s: float = 1e-6) -> float:
    """TTB-2D's end time: a bisection for travel = v·t that stops within ~1e-6 s (B10)."""
    t1, step = 0.0, 1.0
    while True:
        signs = np.sign(travel_m - speed_m_s * t1) + np.sign(travel_m - speed_m_s * (t1 + step))
        if signs == 0:
            if step > tol_s:
                step /= 2
            else:
                return t1 + step / 2
        elif signs == 1:
            return t1 + step
        else:
            t1 += step


def time_grid(travel_m: float, speed_m_s: float, max_frequency_hz: float,
              dt_s: float | None = None, ttb2d_compat: bool = False) -> np.ndarray:
    """Times of the crossing, t_n = n·Δt, n = 0 … ceil(T/Δt), T = travel/speed.

    Δt = ``dt_s`` if given (it must resolve f_max: Δt ≤ 1/(2·f_max)), else exactly 1/(2·f_max);
    the last step passes T by less than one step. Δt does not depend on the speed, so crossings
    of one infrastructure at different speeds share one factorised effective matrix.
    ``ttb2d_compat`` follows TTB-2D instead: ceil(2·f_max·T) equal steps over T from its
    bisection (e.g. 3.9599995613 s instead of 3.96 s).
    """
    if not (speed_m_s > 0 and math.isfinite(speed_m_s)):
        raise ScenarioError(f"train.speed: got {speed_m_s} m/s; allowed: > 0")
    if not 0 < max_frequency_hz < math.inf:
        raise ScenarioError(f"solver.max_frequency_hz: got {max_frequency_hz}; allowed: a finite number > 0")
    limit = 1 / (2 * max_frequency_hz)
    if dt_s is not None and not (0 < dt_s <= limit * (1 + 1e-9)):
        raise ScenarioError(
            f"solver.dt_s: got {dt_s} s; allowed: 0 < dt_s <= {limit:.6g} s, the Nyquist step "
            f"of solver.max_frequency_hz = {max_frequency_hz} Hz (raise dt_s only with a lower "
            "max_frequency_hz)")
    if ttb2d_compat:
        duration = ttb2d_end_time(travel_m, speed_m_s)
        steps = math.ceil(2 * max_frequency_hz * duration - 1e-9) if dt_s is None else \
            math.ceil(duration / dt_s - 1e-9)
        return np.linspace(0.0, duration, max(steps, 1) + 1)
    dt = limit if dt_s is None else dt_s
    steps = max(math.ceil(travel_m / speed_m_s / dt - 1e-9), 1)
    return dt * np.arange(steps + 1)
