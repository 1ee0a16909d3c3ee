"""Settings a scenario file fills that are not the physical system: the mesh (``[geometry]``)
and the time integration (``[solver]``). They live below the model and the solver, which read
them, so loading a scenario needs neither."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import require, unknown_name

SCHEMES = {
    "average_acceleration": (0.5, 0.25),   # γ, β: unconditionally stable, no numerical damping
    "damped": (0.6, 0.3025),               # TTB-2D's NewMark_damp = 1: damps high frequencies
}


@dataclass(frozen=True)
class MeshSettings:
    """Lengths and mesh density (TTB-2D §2: approach and after lengths snap to sleepers)."""

    approach_length_m: float = 30.0
    after_length_m: float = 30.0
    rail_elements_per_sleeper: int = 2
    bridge_elements_per_sleeper: int = 2
    bridge_element_length_m: float = 0.5     # track-less mode only
    reduced_track: bool = False              # TTB-2D "redux": no track under the train at t = 0

    def __post_init__(self):
        for name in ("approach_length_m", "after_length_m"):
            v = getattr(self, name)
            require(isinstance(v, (int, float)) and 0 <= v < math.inf, f"geometry.{name}", v, ">= 0")
        for name in ("rail_elements_per_sleeper", "bridge_elements_per_sleeper"):
            v = getattr(self, name)
            require(isinstance(v, int) and v >= 1, f"geometry.{name}", v, "an integer >= 1")
        require(self.bridge_element_length_m > 0, "geometry.bridge_element_length_m",
                self.bridge_element_length_m, "> 0")


@dataclass(frozen=True)
class SolverSettings:
    """How a crossing is integrated."""

    interaction: bool = True            # False: moving constant forces (TTB-2D VBI = 0)
    max_frequency_hz: float = 500.0     # Δt ≈ 1/(2 f_max)
    dt_s: float | None = None
    newmark: str = "average_acceleration"
    ttb2d_compat: bool = False          # replicate TTB-2D's irregularity and start-up conventions
    contact: str = "bonded"             # "bonded" (TTB-2D) or "hertz" (can separate)
    hertz_coefficient_N_m1_5: float | None = None   # one wheel's C_H; None: Zhai/Chen from wheel_radius_m
    wheel_radius_m: float = 0.46

    def __post_init__(self):
        if self.contact not in ("bonded", "hertz"):
            raise unknown_name("solver.contact", str(self.contact), ("bonded", "hertz"))
        require(self.max_frequency_hz > 0, "solver.max_frequency_hz", self.max_frequency_hz, "> 0")
        require(self.wheel_radius_m > 0, "solver.wheel_radius_m", self.wheel_radius_m, "> 0")
        c = self.hertz_coefficient_N_m1_5
        require(c is None or c > 0, "solver.hertz_coefficient_N_m1_5", c, "> 0")
        require(not (self.contact == "hertz" and (self.ttb2d_compat or not self.interaction)),
                "solver.contact", self.contact, "'bonded' with ttb2d_compat or interaction = false")
