"""Onboard, bridge and track sensors sampled through realistic measurement chains.

What a sensor is (`spec`, `presets`, `layouts`) sits below the scenario, which lists sensors;
reading one from a result (`quantities`) and its measurement chain (`chain`, scipy.signal) sit
above the result. The names below load their module on first use.
"""

from __future__ import annotations

import importlib

_API = {
    "Observation": "chain", "observe": "chain", "observe_realisations": "chain",
    "LAYOUTS": "layouts", "layout": "layouts", "PRESETS": "presets", "sensor_from_dict": "presets",
    "KINDS": "spec", "SensorSpec": "spec",
}
__all__ = list(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(f"{__name__}.{_API[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
