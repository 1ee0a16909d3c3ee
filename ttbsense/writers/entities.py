"""Rerun entity paths of a crossing, built in this one place for the recording (`writers.rerun`)
and the dataset's ``rerun_entity_path`` column (`writers.parquet`).

An id becomes one path part escaped by Rerun's own rule (`rerun.escape_entity_path_part`: letters,
digits, ``_``, ``-`` and ``.`` stay, the rest is backslash-escaped), taken from the compiled
``rerun_bindings`` module that rerun-sdk ships (10 ms to load, against ~0.8 s for ``rerun``).
"""

from __future__ import annotations

from functools import lru_cache


@lru_cache(maxsize=1)
def _escaper():
    try:
        from rerun_bindings import escape_entity_path_part
    except ImportError:                     # another layout of rerun-sdk: its public function
        from rerun import escape_entity_path_part
    return escape_entity_path_part


def escape_part(part: str) -> str:
    """One entity-path part, escaped exactly as `rerun.escape_entity_path_part` does."""
    return str(_escaper()(str(part)))


def sensor_entity(spec) -> str:
    """Entity path of a sensor: two series, 0 = noisy (as recorded), 1 = clean."""
    return f"/sensors/{spec.family}/{escape_part(spec.id)}"
