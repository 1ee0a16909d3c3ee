"""Environmental and operational variability: bridge temperature → E, vehicle payload.

Temperature laws give E(T)/E₀; the bridge's catalog E holds at ``reference_temperature_C``, so
E(T) = E_catalog · f(T)/f(T_ref).

- ``linear``: f(T) = 1 − 0.125·T/29.13, from E(T) = (29.13 − 0.125·T) GPa (Ferguson;
  −12.9 % in E from 0 to 30 °C);
- ``freezing``: f(T) = Q + S·T + R·(1 − erf((T − K)/τ)), (Q, S, K, τ, R) = (1.0129, −0.0048,
  0.1977, 3.1466, 0.1977) (TTB-2D fork, stiffening below 0 °C);
- ``none``: f ≡ 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import require, unknown_name

FREEZING = {"Q": 1.0129, "S": -0.0048, "K": 0.1977, "tau": 3.1466, "R": 0.1977}


def _linear(T: float) -> float:
    return 1 - 0.125 * T / 29.13


def _freezing(T: float) -> float:
    p = FREEZING
    return p["Q"] + p["S"] * T + p["R"] * (1 - math.erf((T - p["K"]) / p["tau"]))


LAWS = {"none": lambda T: 1.0, "linear": _linear, "freezing": _freezing}


def temperature_factor(temperature_C: float, law: str) -> float:
    """E(T)/E₀ of a temperature law."""
    if law not in LAWS:
        raise unknown_name("environment.temperature_law", law, LAWS)
    return LAWS[law](temperature_C)


@dataclass(frozen=True)
class Environment:
    """Bridge temperature and its effect on the bridge's Young's modulus."""

    temperature_C: float = 20.0
    temperature_law: str = "none"
    reference_temperature_C: float = 20.0

    def __post_init__(self):
        for name in ("temperature_C", "reference_temperature_C"):
            v = getattr(self, name)
            require(isinstance(v, (int, float)) and -60 <= v <= 80, f"environment.{name}", v,
                    "a temperature in −60 … 80 °C")
        temperature_factor(self.temperature_C, self.temperature_law)

    @property
    def youngs_modulus_factor(self) -> float:
        """E(T)/E(T_ref) applied to the bridge."""
        law = self.temperature_law
        return temperature_factor(self.temperature_C, law) / temperature_factor(self.reference_temperature_C, law)


def with_payload(spec, payload_kg: float):
    """A vehicle carrying ``payload_kg`` spread like the body: mass and pitch inertia scale together."""
    require(isinstance(payload_kg, (int, float)) and payload_kg > -spec.body_mass_kg,
            "train.payload_kg", payload_kg, f"> −{spec.body_mass_kg} kg (the body mass)")
    if payload_kg == 0:
        return spec
    m = spec.body_mass_kg
    scale = (m + payload_kg) / m
    if hasattr(spec, "body_pitch_inertia_kg_m2"):
        return spec.with_(body_mass_kg=m + payload_kg,
                          body_pitch_inertia_kg_m2=spec.body_pitch_inertia_kg_m2 * scale)
    return spec.with_(body_mass_kg=m + payload_kg)
