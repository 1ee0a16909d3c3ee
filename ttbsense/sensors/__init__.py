"""Onboard, bridge and track sensors sampled through realistic measurement chains."""

from .chain import Observation, observe, observe_realisations
from .layouts import LAYOUTS, layout
from .presets import PRESETS
from .spec import KINDS, SensorSpec, sensor_from_dict

__all__ = ["Observation", "observe", "observe_realisations", "LAYOUTS", "layout", "PRESETS", "KINDS", "SensorSpec",
           "sensor_from_dict"]
