"""Model channels: the bridge response at the output sections as noise-free sensor records.

A crossing without sensors still has a response worth keeping: deck displacement, acceleration
and bending moment at each ``[output] sections_m`` (the node nearest each midspan when none are
given, `Result.output_sections`). Here they become ideal sensors at the solver rate (no band,
noise, quantisation or dropouts: ``noisy`` equals ``clean``), so a one-crossing dataset carries
them as ordinary channels ``section{i}_disp`` [m], ``section{i}_accel`` [m/s²] and
``section{i}_moment`` [N·m], and ``sensors.parquet`` says where each section is.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import ScenarioError
from .chain import Observation
from .spec import SensorSpec

PRESET = "model"
SOURCE = "ttbsense model response at an output section (noise-free, solver rate)"

#: id suffix -> (sensor kind, SectionResponse field)
CHANNELS = {"disp": ("bridge_displacement", "disp_m"), "accel": ("bridge_accelerometer", "accel_m_s2"),
            "moment": ("bending_moment", "bending_moment_Nm")}


def section_observations(result) -> tuple[Observation, ...]:
    """Noise-free records of every channel at every output section, at the solver steps."""
    rate = 1.0 / float(result.dt_s)
    seed = result.observations[0].seed if result.observations else 0
    out = []
    for i, sec in enumerate(result.output_sections()):
        for suffix, (kind, field) in CHANNELS.items():
            spec = SensorSpec(id=f"section{i}_{suffix}", kind=kind, preset=PRESET, x_m=float(sec.x_m),
                              rate_hz=rate, source=SOURCE)
            values = np.asarray(getattr(sec, field), np.float64)
            out.append(Observation(spec, np.asarray(result.t_s, np.float64), values, values, seed))
    return tuple(out)


def check_ids_free(scenario) -> None:
    """Refuse, before any work, sensor ids of the form ``section{i}_{disp,accel,moment}`` for a
    section the scenario has: they are the model's section channels."""
    n = len(scenario.sections_m) or max(1, len(scenario.bridge.supports) - 1)   # or one per span
    reserved = {f"section{i}_{suffix}" for i in range(n)
                for suffix in ("disp", "accel", "moment")}
    taken = sorted({s.id for s in scenario.sensors} & reserved)
    if taken:
        raise ScenarioError(f"sensors: the ids {taken} are reserved for the model's section "
                            "channels; rename those sensors")


def with_section_channels(result):
    """The result with the section channels appended to its observations (ids must be free)."""
    extra = section_observations(result)
    taken = {o.id for o in result.observations} & {o.id for o in extra}
    if taken:
        raise ScenarioError(f"sensors: the ids {sorted(taken)} are reserved for the model's section "
                            "channels; rename those sensors")
    return dataclasses.replace(result, observations=tuple(result.observations) + extra)
