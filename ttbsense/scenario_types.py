"""The types of a scenario's values, checked on the raw tables before they are parsed.

A table that mirrors a dataclass takes each field's annotation: ``float`` is a finite TOML number
(not a boolean; ``inf`` only where the field's default is infinite), ``int`` a TOML integer
(2.7 is refused, not truncated), ``bool`` a TOML boolean (``"no"`` is refused, not truthy),
``str`` a string, ``tuple[float, ...]`` a list of finite numbers. The keys the parser reads by
hand (`HAND_PARSED`) carry their types here. Errors name the key, the value and the type.
"""

from __future__ import annotations

import dataclasses
import math

from .errors import ScenarioError

NUMBER, INTEGER, BOOLEAN, STRING, NUMBERS, INTEGERS, STRINGS = (
    "a finite number", "an integer", "a boolean (true or false)", "a string", "a list of finite numbers",
    "a list of integers", "a list of strings")

#: Keys the parser reads itself: dotted key -> allowed types (any of them).
HAND_PARSED = {
    "name": (STRING,),
    "train.preset": (STRING,), "train.vehicles": (STRINGS,), "train.speed_km_h": (NUMBER,),
    "train.speed_m_s": (NUMBER,), "train.payload_kg": (NUMBER, NUMBERS),
    "track.preset": (STRING,),
    "bridge.preset": (STRING,), "bridge.length_m": (NUMBER,),
    "output.sections_m": (NUMBERS,), "output.sleepers_from_bridge": (INTEGERS,),
    "sensors.layouts": (STRING, STRINGS), "sensors.seed": (INTEGER,),
}
WHOLE = {"train.sprung_mass"}                 # tables that are a whole dataclass (required fields)
SPECIAL_STRINGS = {"inf", "rigid", "free"}    # stand for infinite or zero stiffnesses and ranges


def _is(value, kind: str, allow_inf: bool = False) -> bool:
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind == NUMBER:
        return number and (math.isfinite(value) or (allow_inf and not math.isnan(value)))
    if kind == INTEGER:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == BOOLEAN:
        return isinstance(value, bool)
    if kind == STRING:
        return isinstance(value, str)
    item = {NUMBERS: NUMBER, INTEGERS: INTEGER, STRINGS: STRING}[kind]
    return isinstance(value, list) and all(_is(v, item) for v in value)


def _kind(annotation: str) -> str | None:
    """The allowed type of a dataclass field's annotation string (None: not checked here)."""
    a = {p.strip() for p in str(annotation).split("|")} - {"None"}
    return {frozenset({"float"}): NUMBER, frozenset({"int"}): INTEGER, frozenset({"bool"}): BOOLEAN,
            frozenset({"str"}): STRING, frozenset({"tuple[float, ...]"}): NUMBERS,
            frozenset({"tuple[int, ...]"}): INTEGERS}.get(frozenset(a))


def check(field: str, value, kinds: tuple[str, ...], allow_inf: bool = False) -> None:
    if not any(_is(value, k, allow_inf) for k in kinds):
        raise ScenarioError(f"{field}: got {value!r} ({type(value).__name__}); allowed: {' or '.join(kinds)}")


def check_table(field: str, table, cls, strings: set[str] = frozenset(), required: bool = False) -> None:
    """Each key of ``table`` that names a field of dataclass ``cls`` against its annotation;
    values in ``strings`` are left to the parser (e.g. "rigid"). ``required``: the table is the
    whole dataclass, so fields without a default (but ``name``) must be given."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{field}: got {table!r}; allowed: a table")
    for f in dataclasses.fields(cls):
        if required and f.name != "name" and f.name not in table and f.default is dataclasses.MISSING \
                and f.default_factory is dataclasses.MISSING:
            raise ScenarioError(f"{field}.{f.name}: missing; allowed: {_kind(f.type) or 'a value'} (required)")
        if f.name not in table or not f.init:
            continue
        kind = _kind(f.type)
        value = table[f.name]
        if kind is None or (isinstance(value, str) and value in strings) or (value is None and "None" in str(f.type)):
            continue
        default = f.default if f.default is not dataclasses.MISSING else None
        check(f"{field}.{f.name}", value, (kind,), allow_inf=isinstance(default, float) and math.isinf(default))


def check_scenario_types(data: dict, tables: dict, lists: dict) -> None:
    """Check a raw scenario dict. ``tables``: dotted table -> dataclass whose fields it takes;
    ``lists``: dotted list of tables -> (class of an entry, or a function entry -> class or None)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario: got {data!r}; allowed: a table")
    for dotted, kinds in HAND_PARSED.items():
        found, value = _lookup(data, dotted)
        if found:
            check(dotted, value, kinds)
    for dotted, cls in tables.items():
        found, table = _lookup(data, dotted)
        if found:
            check_table(dotted, table, cls, required=dotted in WHOLE)
    for dotted, pick in lists.items():
        found, entries = _lookup(data, dotted)
        if not found:
            continue
        if not isinstance(entries, list):
            raise ScenarioError(f"{dotted}: got {entries!r}; allowed: a list of tables")
        for i, entry in enumerate(entries):
            if not isinstance(entry, dict):
                raise ScenarioError(f"{dotted}[{i}]: got {entry!r}; allowed: a table")
            kind = entry.get("type")
            if "type" in entry and not isinstance(kind, str):
                raise ScenarioError(f"{dotted}[{i}].type: got {kind!r}; allowed: a string")
            cls = pick(entry) if not isinstance(pick, type) else pick
            if cls is not None:
                check_table(f"{dotted}[{i}]", entry, cls, SPECIAL_STRINGS)


def _lookup(data: dict, dotted: str):
    node = data
    parts = dotted.split(".")
    for j, k in enumerate(parts):
        if not isinstance(node, dict):
            raise ScenarioError(f"{'.'.join(parts[:j])}: got {node!r}; allowed: a table")
        if k not in node:
            return False, None
        node = node[k]
    return True, node
