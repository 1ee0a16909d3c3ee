"""ttbsense: train–track–bridge interaction crossings turned into labelled sensor data.

    from ttbsense import load_scenario, simulate
    result = simulate(load_scenario("scenarios/ttb2d_example.toml"))

Importing the package is light: the solver, writers and plots load on first use.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = {
    "Scenario": "ttbsense.scenario", "load_scenario": "ttbsense.scenario",
    "simulate": "ttbsense.simulation", "build": "ttbsense.simulation",
    "observe": "ttbsense.sensors", "open_dataset": "ttbsense.dataset",
    "write_dataset": "ttbsense.writers.parquet", "write_recording": "ttbsense.writers.rerun",
    "generate": "ttbsense.campaign", "load_recipe": "ttbsense.campaign",
}
__all__ = ["__version__", "catalog", *_API]


def __getattr__(name: str):
    if name == "catalog":
        return importlib.import_module("ttbsense.catalog")
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'ttbsense' has no attribute {name!r}")
