"""Local rail and wheel defects that excite the wheel–rail contact: dipped joint, step, wheel flat.

Shapes are smooth so that r, ṙ and r̈ stay bounded:
- dipped joint at x_j: r = −a·(1 + cos(π(x − x_j)/l))/2 for |x − x_j| < l, depth a = angle·l;
- step at x_s: r = h·S((x − x_s)/ramp), S the C² smoothstep 6u⁵ − 15u⁴ + 10u³ on [0, 1];
- wheel flat of length L on a wheel of radius R (depth d = L²/(16R)), met once per turn
  (2πR of travel): r = −d·(1 − cos(2πs/L))/2 for the flat's arc s ∈ [0, L].
Rail defects are placed from the bridge start (negative: on the approach).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..errors import ScenarioError, check_keys, require, unknown_name


@dataclass(frozen=True)
class DippedJoint:
    x_from_bridge_m: float
    angle_rad: float = 0.005
    half_length_m: float = 0.5
    kind = "dipped_joint"

    def shape(self, x):
        u = (x - self.x_from_bridge_m) / self.half_length_m
        a = self.angle_rad * self.half_length_m
        inside = np.abs(u) < 1
        c, s = np.cos(np.pi * u), np.sin(np.pi * u)
        k = np.pi / self.half_length_m
        return (np.where(inside, -a * (1 + c) / 2, 0.0), np.where(inside, a * k * s / 2, 0.0),
                np.where(inside, a * k * k * c / 2, 0.0))


@dataclass(frozen=True)
class Step:
    x_from_bridge_m: float
    height_m: float = 0.001
    ramp_m: float = 0.02
    kind = "step"

    def shape(self, x):
        u = np.clip((x - self.x_from_bridge_m) / self.ramp_m, 0, 1)
        h, L = self.height_m, self.ramp_m
        return (h * (6 * u**5 - 15 * u**4 + 10 * u**3), h * 30 * (u**4 - 2 * u**3 + u**2) / L,
                h * 60 * (2 * u**3 - 3 * u**2 + u) / L**2)


@dataclass(frozen=True)
class WheelFlat:
    vehicle: int = 0
    wheel: int = 0
    length_m: float = 0.05
    wheel_radius_m: float = 0.46
    phase_m: float = 0.0          # travel of the wheel before the flat first meets the rail
    kind = "wheel_flat"

    @property
    def depth_m(self) -> float:
        return self.length_m**2 / (16 * self.wheel_radius_m)

    def shape(self, travel):
        s = np.mod(travel - self.phase_m, 2 * np.pi * self.wheel_radius_m)
        inside = s < self.length_m
        k = 2 * np.pi / self.length_m
        d = self.depth_m
        return (np.where(inside, -d * (1 - np.cos(k * s)) / 2, 0.0),
                np.where(inside, -d * k * np.sin(k * s) / 2, 0.0),
                np.where(inside, -d * k * k * np.cos(k * s) / 2, 0.0))


DEFECTS = {c.kind: c for c in (DippedJoint, Step, WheelFlat)}


def defect_from_dict(data: dict, field: str):
    require(isinstance(data, dict), field, data, "a table with a 'type' key")
    kind = data.get("type")
    if kind not in DEFECTS:
        raise unknown_name(f"{field}.type", str(kind), DEFECTS)
    args = {k: v for k, v in data.items() if k != "type"}
    check_keys(field, args, {f.name for f in fields(DEFECTS[kind])})
    d = DEFECTS[kind](**args)
    for name in ("angle_rad", "half_length_m", "ramp_m", "length_m", "wheel_radius_m"):
        if hasattr(d, name):
            require(getattr(d, name) > 0, f"{field}.{name}", getattr(d, name), "> 0")
    return d


def add_defects(defects, x_wheels: np.ndarray, wheel_travel: np.ndarray, bridge_start_m: float,
                wheel_slices, speed_m_s: float, r, rd, rdd) -> None:
    """Add every defect's r, ṙ = v·r', r̈ = v²·r'' under the wheels (arrays (nt, nw), in place)."""
    v = speed_m_s
    for d in defects:
        if isinstance(d, WheelFlat):
            if not 0 <= d.vehicle < len(wheel_slices):
                raise ScenarioError(f"track.defects: wheel_flat.vehicle {d.vehicle} does not exist")
            cols = range(wheel_slices[d.vehicle].start, wheel_slices[d.vehicle].stop)
            if not 0 <= d.wheel < len(cols):
                raise ScenarioError(f"track.defects: wheel_flat.wheel {d.wheel} does not exist")
            i = cols[d.wheel]
            h, h1, h2 = d.shape(wheel_travel[:, i])
            r[:, i] += h
            rd[:, i] += v * h1
            rdd[:, i] += v * v * h2
        else:
            h, h1, h2 = d.shape(x_wheels - bridge_start_m)      # shapes use x from the bridge
            r += h
            rd += v * h1
            rdd += v * v * h2
