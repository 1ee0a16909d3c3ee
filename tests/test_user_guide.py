"""The user guide stays true: the scenario reference is what the parser accepts, the results
reference names what a crossing returns and writes, the TTB-2D map cites names that exist, and
every worked example runs."""

from __future__ import annotations

import copy
import dataclasses
import re
from pathlib import Path

import pytest

from ttbsense import schema
from ttbsense.cli import CATALOG_KINDS, catalog_entries, main
from ttbsense.errors import ScenarioError
from ttbsense.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "ttbsense" / "docs"
PROBE = "zz_not_a_key"


def parse(data: dict) -> Scenario:
    return Scenario.from_dict(copy.deepcopy(data))


def error_of(data: dict) -> str:
    with pytest.raises(ScenarioError) as err:
        parse(data)
    return str(err.value)


def listed(message: str, label: str) -> set[str]:
    """The names an error message lists after 'Allowed keys:' or 'Valid names:'."""
    m = re.search(re.escape(label) + r" (.*)\.$", message)
    assert m, message
    return set(m.group(1).split(", "))


def table_node(data: dict, k: schema.Key) -> dict:
    """The dict that holds key ``k`` in ``data`` (its list item for list tables)."""
    node = data
    path = k.table.split("[")[0]
    for p in path.split(".") if path else []:
        node = node[p]
    return node[-1] if "[" in k.table else node


# ------------------------------------------------------------------------------------------------
# Scenario reference


def test_reference_file_is_the_generated_one(capsys):
    shipped = (DOCS / "scenario_reference.md").read_text()
    assert shipped == schema.markdown(), "regenerate: ttbsense schema --markdown > " \
                                         "ttbsense/docs/scenario_reference.md"
    assert main(["schema", "--markdown"]) == 0
    assert capsys.readouterr().out == shipped


def test_reference_lists_every_key_once():
    shipped = (DOCS / "scenario_reference.md").read_text()
    rows = re.findall(r"^\| `([^`]+)` \|", shipped, flags=re.M)
    assert sorted(rows) == sorted(k.key for k in schema.keys())
    assert len(rows) == len(set(rows))


def test_parser_keys_are_the_documented_keys():
    """Both ways: an unknown key in each table makes the parser list its keys; they must be the
    documented ones."""
    by_table: dict[str, set[str]] = {}
    for k in schema.keys():
        by_table.setdefault(k.table, set()).add(k.name)
    sections = {k.section for k in schema.keys() if k.section}
    data = copy.deepcopy(schema.BASE)
    data[PROBE] = 1
    assert listed(error_of(data), "Allowed keys:") == by_table[""] | sections
    checked = 0
    for table, names in by_table.items():
        if table == "" or table.endswith("[]") and names == {"type"}:
            continue                                  # top level above; list types below
        first = next(k for k in schema.keys() if k.table == table)
        data = schema.example_dict(first.key)
        table_node(data, first)[PROBE] = 1
        allowed = listed(error_of(data), "Allowed keys:")
        assert allowed == names, (table, allowed ^ names)
        checked += 1
    assert checked >= 20


def test_every_key_is_accepted_and_acts():
    """Each documented key, set to its example, parses; an optional one changes the scenario."""
    for k in schema.keys():
        data = schema.example_dict(k.key)
        sc = parse(data)
        if not k.optional or k.example == k.default_value:
            continue
        without = copy.deepcopy(data)
        table_node(without, k).pop(k.name)
        assert parse(without).to_dict() != sc.to_dict(), f"{k.key} = {k.example!r} has no effect"


def test_every_key_is_described_with_unit_and_reference():
    labels = set(schema.REFERENCES)
    for k in schema.keys():
        assert k.documented and k.description and k.description != "(undocumented)", k.key
        assert k.reference, k.key
        for part in k.reference.split(";"):
            label = re.match(r"\s*([A-Za-z0-9-]+)", part).group(1)
            assert label in labels, (k.key, label)
        suffix_unit = schema.unit_of(k.name)
        if suffix_unit != "–":
            assert k.unit == suffix_unit, (k.key, k.unit)
    assert schema.unit_of("bridge_pad_damping_Ns_m") == "N·s/m"
    assert schema.unit_of("rotational_stiffness_Nm_rad") == "N·m/rad"
    assert schema.unit_of("speed_km_h") == "km/h" and schema.unit_of("speed_m_s") == "m/s"
    assert schema.unit_of("dt_s") == "s" and schema.unit_of("damping_ratio") == "–"


def test_named_values_are_the_parsers():
    """Every documented name parses, and a bad one is answered with documented names only."""
    named = [k for k in schema.keys() if k.names]
    assert {"train.preset", "irregularity.psd", "solver.newmark", "sensors.sensor[].kind",
            "bridge.damage[].type"} <= {k.key for k in named}
    for k in named:
        as_list = isinstance(k.example, list)
        for name in k.names:
            parse(schema.example_dict(k.key, [name] if as_list else name))
        message = error_of(schema.example_dict(k.key, ["zz_bogus"] if as_list else "zz_bogus"))
        assert listed(message, "Valid names:") <= set(k.names), k.key


def test_defaults_are_the_parsers():
    """The default a key documents is what a scenario without it gets."""
    sc = parse(schema.BASE)
    for k in schema.keys():
        if k.table in ("irregularity", "geometry", "solver", "environment") and \
                k.name not in schema.BASE.get(k.table, {}):
            assert getattr(getattr(sc, k.table), k.name) == k.default_value, k.key
    assert sc.bridge.name == schema.key("bridge.preset").default_value
    assert sc.track_name == schema.key("track.preset").default_value
    assert sc.bridge.damping_ratio == schema.key("bridge.overrides.damping_ratio").default_value


def test_schema_cli_text(capsys):
    assert main(["schema", "solver"]) == 0
    out = capsys.readouterr().out
    assert all(k.key in out for k in schema.keys() if k.section == "solver")
    assert "train.preset" not in out
    assert main(["schema", "solvr"]) == 2
    assert "Did you mean 'solver'" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------------
# Catalog


@pytest.mark.parametrize("kind", CATALOG_KINDS)
def test_catalog_lists_every_entry_with_its_source(kind, capsys):
    entries = catalog_entries(kind)
    assert entries and all(source.strip() for _, _, source in entries), kind
    assert main(["catalog", kind]) == 0
    out = capsys.readouterr().out
    for name, _, source in entries:
        assert f"  {name}: " in out and source in out


def test_catalog_sources_cite_ttb2d_for_its_vehicles():
    from ttbsense.catalog import TRAINS
    from ttbsense.catalog.trains import TRAIN_SOURCES

    assert set(TRAIN_SOURCES) == set(TRAINS)
    assert all("TTB-2D" in source for _, _, source in catalog_entries("vehicles"))
    assert main(["catalog", "sensor"]) == 2
