"""Bridge beams (Euler-Bernoulli, uniform) and their supports (TTB-2D §5)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from ttbsense.catalog.fields import POSITIVE, RATIO, check_fields, replace_fields
from ttbsense.catalog.registry import Registry
from ttbsense.errors import ScenarioError, require

#: Support stiffness: math.inf = rigid, 0 = free, > 0 = spring.
RIGID = math.inf
_STIFFNESS = (lambda v: v >= 0.0, "0 (free), > 0 (spring) or math.inf (rigid)")
_FINITE = (math.isfinite, "a finite number")


@dataclass(frozen=True)
class Support:
    """Point support at x_m [m] from the bridge's left end. Stiffness [N/m], [N m/rad]: inf rigid, 0 free."""

    x_m: float
    vertical_stiffness_N_m: float = RIGID
    rotational_stiffness_Nm_rad: float = 0.0

    def __post_init__(self):
        self._validate("support")

    def _validate(self, label: str) -> None:
        check_fields(self, label, {"x_m": _FINITE, "vertical_stiffness_N_m": _STIFFNESS,
                                    "rotational_stiffness_Nm_rad": _STIFFNESS})


@dataclass(frozen=True)
class BridgeSpec:
    """Uniform bridge beam: length m, E Pa, I m⁴, mass kg/m, Rayleigh damping ratio xi (0.01 = 1 %)."""

    name: str
    length_m: float
    youngs_modulus_Pa: float
    second_moment_m4: float
    mass_kg_m: float
    damping_ratio: float
    supports: tuple[Support, ...]
    source: str = ""
    section_depth_m: float | None = None   # for strain at the bottom fibre (sensors)

    def __post_init__(self):
        require(isinstance(self.name, str) and self.name != "", "bridge.name", self.name, "a non-empty string")
        check_fields(self, "bridge", {"length_m": POSITIVE, "youngs_modulus_Pa": POSITIVE,
                                       "second_moment_m4": POSITIVE, "mass_kg_m": POSITIVE,
                                       "damping_ratio": RATIO})
        sups = self.supports
        require(isinstance(sups, (tuple, list)) and len(sups) > 0, "bridge.supports", sups,
                "a non-empty sequence of Support or (x_m, k_vertical, k_rotational)")
        out = []
        for i, s in enumerate(sups):
            field = f"bridge.supports[{i}]"
            if not isinstance(s, Support):
                require(isinstance(s, (tuple, list)) and len(s) == 3, field, s,
                        "a Support or (x_m, k_vertical, k_rotational)")
                try:
                    s = Support(*s)
                except ScenarioError as err:
                    raise ScenarioError(str(err).replace("support.", f"{field}.", 1)) from None
            s._validate(field)
            require(0.0 <= s.x_m <= self.length_m, f"{field}.x_m", s.x_m, f"0 <= x_m <= {self.length_m!r}")
            out.append(s)
        object.__setattr__(self, "supports", tuple(out))

    @property
    def EI_Nm2(self) -> float:
        """Bending stiffness E·I [N m²]."""
        return self.youngs_modulus_Pa * self.second_moment_m4

    def with_(self, **changes) -> BridgeSpec:
        """Copy with some fields changed (validated). Supports are not moved when length_m changes."""
        return replace_fields(self, "bridge", changes)


def _length(length_m) -> float:
    ok = isinstance(length_m, numbers.Real) and not isinstance(length_m, bool)
    require(ok and 0 < length_m < math.inf, "bridge.length_m", length_m, "finite > 0")
    return float(length_m)


def simply_supported(length_m: float) -> tuple[Support, ...]:
    """TTB 'SP': rigid vertical supports at 0 and L, rotations free."""
    return continuous(length_m, 1)


def fixed_fixed(length_m: float) -> tuple[Support, ...]:
    """TTB 'FF': both ends clamped (vertical and rotation rigid)."""
    L = _length(length_m)
    return Support(0.0, RIGID, RIGID), Support(L, RIGID, RIGID)


def continuous(length_m: float, n_spans: int) -> tuple[Support, ...]:
    """n_spans equal spans: rigid vertical supports at i·L/n_spans (i = 0..n_spans), rotations free."""
    L = _length(length_m)
    ok = isinstance(n_spans, numbers.Integral) and not isinstance(n_spans, bool) and n_spans >= 1
    require(ok, "bridge.n_spans", n_spans, "an integer >= 1")
    return tuple(Support(L if i == n_spans else L * i / n_spans, RIGID, 0.0) for i in range(n_spans + 1))


#: Bridge presets.
BRIDGES = Registry("bridge.preset", {
    "Xia2003_50m": BridgeSpec(
        "Xia2003_50m", 50.0, 35e9, 51.3, 69000.0, 0.01, simply_supported(50.0),
        source="Xia, Zhang & De Roeck (2003); TTB-2D default bridge (A03)",
        section_depth_m=3.0),   # not in the source: a typical L/17 box girder, for strain sensors
}, passes=(BridgeSpec,),
    what="a bridge preset name or BridgeSpec")


get_bridge = BRIDGES.lookup


__all__ = ["RIGID", "Support", "BridgeSpec", "simply_supported", "fixed_fixed", "continuous",
           "BRIDGES", "get_bridge"]
