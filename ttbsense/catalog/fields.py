"""Checks shared by the catalog specs: numeric field rules and replacement with did-you-mean."""

from __future__ import annotations

import dataclasses
import math
import numbers

from ttbsense.errors import check_keys, require

# Validation rules shared by the catalog specs: (test on a float, allowed-text).
POSITIVE = (lambda v: 0.0 < v < math.inf, "finite > 0")
NON_NEGATIVE = (lambda v: 0.0 <= v < math.inf, "finite >= 0")
RATIO = (lambda v: 0.0 <= v < 1.0, "0 <= value < 1")


def check_fields(obj, label: str, rules: dict) -> None:
    """Check numeric fields of a frozen dataclass and store them as float.

    ``rules`` maps field name -> (test, allowed). A failure raises ScenarioError naming
    ``label.field``. A None value is skipped (optional field).
    """
    for field, (test, allowed) in rules.items():
        value = getattr(obj, field)
        if value is None:
            continue
        ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
        require(ok and not math.isnan(value) and test(float(value)), f"{label}.{field}", value, allowed)
        object.__setattr__(obj, field, float(value))


def replace_fields(obj, label: str, changes: dict):
    """dataclasses.replace with a 'did you mean' error for unknown field names."""
    check_keys(label, changes, [f.name for f in dataclasses.fields(obj)])
    return dataclasses.replace(obj, **changes)
