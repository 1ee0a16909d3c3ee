"""Sensor specification: what is measured where, and the measurement chain's parameters."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..errors import require, unknown_name

#: kind -> (unit, family, where): onboard sensors sit on a vehicle, bridge sensors at x on the
#: bridge (bridge-local), track sensors at x from the bridge start or on a sleeper.
KINDS = {
    "body_accelerometer": ("m/s^2", "accel", "vehicle"),
    "bogie_accelerometer": ("m/s^2", "accel", "vehicle"),
    "axle_box_accelerometer": ("m/s^2", "accel", "wheel"),
    "contact_force": ("N", "force", "wheel"),
    "tachometer": ("m/s", "speed", "vehicle"),
    "gnss": ("m", "position", "vehicle"),
    "bridge_accelerometer": ("m/s^2", "accel", "bridge"),
    "bridge_displacement": ("m", "displacement", "bridge"),
    "inclinometer": ("rad", "rotation", "bridge"),
    "strain_gauge": ("m/m", "strain", "bridge"),
    "bending_moment": ("N·m", "moment", "bridge"),
    "rail_accelerometer": ("m/s^2", "accel", "rail"),
    "sleeper_accelerometer": ("m/s^2", "accel", "sleeper"),
}


@dataclass(frozen=True)
class SensorSpec:
    """One sensor: kind and location, sampling rate and measurement chain (SI units).

    Chain order: sensor band (Butterworth low-pass ``bandwidth_hz``, optional high-pass
    ``highpass_hz``) → anti-alias filter and resampling to ``rate_hz`` → gain error and bias →
    white noise of density ``noise_density`` [unit/√Hz] over min(bandwidth, rate/2), random-walk
    drift ``drift_per_sqrt_s`` [unit/√s] → clipping at ±``range`` → quantisation with step
    2·range/2^bits → dropouts. ``clock_offset_s`` and ``jitter_s`` shift the sample times.
    GNSS: ``noise_density`` is the position σ [m] per fix and ``drift_per_sqrt_s`` its bias walk.
    """

    id: str
    kind: str
    preset: str | None = None
    vehicle: int = 0                  # onboard sensors
    wheel: int = 0                    # axle box / contact force: wheel of that vehicle (0 = front)
    bogie: int = 0                    # bogie accelerometer: 0 front, 1 rear
    position_m: float = 0.0           # along the body (from the CG) or bogie (from its centre), + forward
    x_m: float | None = None          # bridge-local x (bridge sensors); from the bridge start (rail)
    sleeper_from_bridge: int | None = None   # sleeper accelerometer
    y_m: float | None = None          # strain gauge: distance from the neutral axis, + up (default bottom fibre)
    rate_hz: float = 200.0
    bandwidth_hz: float | None = None
    highpass_hz: float | None = None
    noise_density: float = 0.0
    drift_per_sqrt_s: float = 0.0
    gain_error: float = 0.0
    bias: float = 0.0
    range: float = math.inf
    bits: int | None = None
    dropout_probability: float = 0.0
    clock_offset_s: float = 0.0
    jitter_s: float = 0.0
    source: str = ""

    def __post_init__(self):
        f = f"sensors[{self.id!r}]"
        require(isinstance(self.id, str) and self.id, "sensors.id", self.id, "a non-empty string")
        if self.kind not in KINDS:
            raise unknown_name(f"{f}.kind", str(self.kind), KINDS)
        for name in ("rate_hz", "bandwidth_hz", "highpass_hz", "noise_density", "drift_per_sqrt_s", "gain_error",
                     "bias", "dropout_probability", "clock_offset_s", "jitter_s", "position_m", "x_m", "y_m"):
            v = getattr(self, name)
            require(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)),
                    f"{f}.{name}", v, "a finite number")
        for name in ("vehicle", "wheel", "bogie", "sleeper_from_bridge"):
            v = getattr(self, name)
            require(v is None or (isinstance(v, int) and not isinstance(v, bool)), f"{f}.{name}", v, "an integer")
        require(isinstance(self.range, (int, float)) and not isinstance(self.range, bool) and not math.isnan(self.range),
                f"{f}.range", self.range, "a number > 0 or inf")
        require(self.rate_hz > 0, f"{f}.rate_hz", self.rate_hz, "> 0")
        for name in ("bandwidth_hz", "highpass_hz"):
            v = getattr(self, name)
            require(v is None or v > 0, f"{f}.{name}", v, "> 0 or absent")
        for name in ("noise_density", "drift_per_sqrt_s", "jitter_s"):
            require(getattr(self, name) >= 0, f"{f}.{name}", getattr(self, name), ">= 0")
        require(self.range > 0, f"{f}.range", self.range, "> 0 (± full scale)")
        require(self.bits is None or (isinstance(self.bits, int) and 1 <= self.bits <= 32),
                f"{f}.bits", self.bits, "an integer 1 … 32")
        require(self.bits is None or math.isfinite(self.range), f"{f}.bits", self.bits,
                "a finite range to quantise over")
        require(0 <= self.dropout_probability < 1, f"{f}.dropout_probability",
                self.dropout_probability, "0 <= p < 1")
        require(self.bogie in (0, 1), f"{f}.bogie", self.bogie, "0 (front) or 1 (rear)")

    @property
    def unit(self) -> str:
        return KINDS[self.kind][0]

    @property
    def family(self) -> str:
        return KINDS[self.kind][1]

    @property
    def where(self) -> str:
        return KINDS[self.kind][2]

    @property
    def quantisation_step(self) -> float | None:
        """ADC step 2·range/2^bits (full scale span over the codes), or None."""
        return None if self.bits is None else 2 * self.range / 2**self.bits

    @property
    def noise_bandwidth_hz(self) -> float:
        """Bandwidth over which the white noise density is integrated."""
        nyquist = self.rate_hz / 2
        return min(self.bandwidth_hz or nyquist, nyquist)

    def with_(self, **changes) -> SensorSpec:
        return dataclasses.replace(self, **changes)


FIELDS = {f.name for f in dataclasses.fields(SensorSpec)}
