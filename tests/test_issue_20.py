"""Issue 20: a scenario without sensors records and exports the bridge response at its sections."""

from __future__ import annotations

import numpy as np
import pytest

from ttbsense.cli import main
from ttbsense.scenario import load_scenario
from ttbsense.simulation import simulate

SENSORLESS = """
name = "crack_no_sensors"
[train]
preset = "Manchester_x1"
speed_km_h = 120
[bridge]
length_m = 12
[[bridge.damage]]
type = "crack"
x_m = 6.0
depth_ratio = 0.3
section_depth_m = 0.8
[geometry]
approach_length_m = 6
after_length_m = 3
[irregularity]
psd = "FRA5"
seed = 4
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """`ttbsense run` of a sensor-less damage scenario without [output] sections_m."""
    root = tmp_path_factory.mktemp("issue20")
    toml = root / "crack_no_sensors.toml"
    toml.write_text(SENSORLESS)
    assert main(["run", str(toml), "--out", str(root / "out")]) == 0
    result = simulate(load_scenario(toml))
    return {"out": root / "out", "result": result}


def test_recording_holds_the_section_channels(run):
    from rerun.chunk import RrdReader

    result = run["result"]
    [mid] = result.output_sections()                 # no sections asked: the midspan node
    assert result.sections == () and mid.x_m == pytest.approx(6.0, abs=0.31)
    path = run["out"] / "crack_no_sensors.rrd"
    got: dict[str, list] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path.startswith("/sections/") and "Scalars:scalars" in batch.schema.names:
            got.setdefault(chunk.entity_path, []).extend(batch.column("Scalars:scalars").to_pylist())
    assert set(got) == {"/sections/displacement", "/sections/acceleration", "/sections/bending_moment"}
    assert len(got["/sections/displacement"]) == result.n_steps
    disp = np.array(got["/sections/displacement"])[:, 0]
    scale = np.abs(mid.disp_m).max() / np.abs(disp).max()          # display unit → m
    assert min(abs(scale / 1e-3 - 1), abs(scale / 1e-6 - 1)) < 1e-9      # mm or µm
    np.testing.assert_allclose(disp * scale, mid.disp_m, rtol=1e-9, atol=1e-15)
    [recording] = RrdReader(path).recordings()
    assert recording.recording_id == "crack_no_sensors"            # named from the scenario


def test_dataset_readable_by_duckdb_and_polars(run):
    duckdb = pytest.importorskip("duckdb")
    pl = pytest.importorskip("polars")

    result = run["result"]
    [mid] = result.output_sections()
    root = run["out"] / "crack_no_sensors_dataset"
    sensors = pl.read_parquet(root / "sensors.parquet")
    assert sensors["sensor_id"].to_list() == ["section0_disp", "section0_accel", "section0_moment"]
    assert sensors["unit"].to_list() == ["m", "m/s^2", "N·m"]
    assert sensors["x_m"].to_list() == [mid.x_m] * 3
    con = duckdb.connect()
    [(n, kinds)] = con.execute(f"select count(*), list(kind order by kind) from "
                               f"'{root / 'sensors.parquet'}'").fetchall()
    assert n == 3 and kinds == ["bending_moment", "bridge_accelerometer", "bridge_displacement"]
    [shard] = (root / "data").glob("*.parquet")
    [(moment,)] = con.execute(f"select section0_moment_clean from '{shard}'").fetchall()
    np.testing.assert_allclose(moment, mid.bending_moment_Nm, rtol=1e-6)       # float32
    signals = pl.read_parquet(shard)
    np.testing.assert_allclose(signals["section0_disp_clean"][0].to_numpy(), mid.disp_m, rtol=1e-6,
                               atol=1e-12)
    np.testing.assert_array_equal(signals["section0_disp"][0].to_numpy(),
                                  signals["section0_disp_clean"][0].to_numpy())   # noise-free
    crossings = pl.read_parquet(root / "crossings.parquet")
    assert crossings["sensor_seed"].to_list() == [None] and crossings["damage_type"][0] == "crack"


def test_an_empty_sensor_table_keeps_its_columns(tmp_path):
    duckdb = pytest.importorskip("duckdb")
    pl = pytest.importorskip("polars")
    import pyarrow.parquet as pq

    from ttbsense.writers.parquet import SENSORS_SCHEMA, sensors_table

    pq.write_table(sensors_table([], {}), tmp_path / "sensors.parquet")
    assert pq.read_schema(tmp_path / "sensors.parquet") == SENSORS_SCHEMA
    assert pl.read_parquet(tmp_path / "sensors.parquet").columns == SENSORS_SCHEMA.names
    [(n,)] = duckdb.connect().execute(f"select count(*) from '{tmp_path / 'sensors.parquet'}'").fetchall()
    assert n == 0


def test_view_checks_its_input_and_offers_the_web_viewer(run, tmp_path, capsys, monkeypatch):
    import subprocess

    assert main(["view", str(tmp_path / "missing.rrd")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "notes.rrd").write_text("not a recording")
    assert main(["view", str(tmp_path / "notes.rrd")]) == 2
    assert "is not a Rerun recording" in capsys.readouterr().err
    assert main(["view", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    rrd = run["out"] / "crack_no_sensors.rrd"
    calls = []
    monkeypatch.setattr(subprocess, "call", lambda cmd, **kw: calls.append(cmd) or 0)
    monkeypatch.setattr("shutil.which", lambda name: "/usr/bin/rerun")
    monkeypatch.setattr("sys.platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(rrd)]) == 1 and calls == []
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no display" in err and "--web" in err
    assert main(["view", str(rrd), "--web", "--port", "9311", "--grpc-port", "9312"]) == 0
    assert calls == [["/usr/bin/rerun", "--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", "9311",
                      "--port", "9312", str(rrd)]]
    assert "http://127.0.0.1:9311/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9312%2Fproxy" in capsys.readouterr().out
    monkeypatch.setenv("DISPLAY", ":0")
    assert main(["view", str(rrd)]) == 0 and calls[-1] == ["/usr/bin/rerun", str(rrd)]


def test_inspect_counts_in_words_and_says_when_there_are_no_sensors(run, tmp_path, capsys):
    from ttbsense.writers.parquet import Crossing, write_dataset

    write_dataset(tmp_path / "bare", [Crossing(0, "train", run["result"])])   # no observations
    assert main(["inspect", str(tmp_path / "bare")]) == 0
    out = capsys.readouterr().out
    assert ": 1 crossing, splits" in out and "sensors: none (labels only)" in out
    assert main(["inspect", str(run["out"] / "crack_no_sensors_dataset")]) == 0
    assert "sensors: section0_disp [m], section0_accel [m/s^2], section0_moment [N·m]" in capsys.readouterr().out


def test_help_shows_the_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["generate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "Rerun recordings of the first N solves (default: 2)" in text
    assert "local processes (default: the CPU count" in text and "(default: None)" not in text
    with pytest.raises(SystemExit):
        main(["plot", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 150)" in text and "(default: figures)" in text and "(default: False)" not in text


def _short(hanging: bool):
    from ttbsense.scenario import Scenario

    d = {"name": "hanging" if hanging else "healthy", "train": {"preset": "Manchester_x1", "speed_km_h": 120},
         "bridge": {"length_m": 12}, "geometry": {"approach_length_m": 6, "after_length_m": 3},
         "solver": {"max_frequency_hz": 150}, "sensors": {"layouts": ["bridge_shm"], "seed": 1}}
    if hanging:
        d["track"] = {"hanging_sleepers": [{"from_bridge": -3, "gap_m": 0.001}]}
        d["bridge"]["damage"] = [{"type": "stiffness_loss", "x_start_m": 5.0, "x_end_m": 6.5, "factor": 0.9}]
    return simulate(Scenario.from_dict(d))


def test_datasets_with_and_without_hanging_sleepers_concatenate(tmp_path):
    """One schema whatever labels a dataset holds: no Arrow null columns, absent numbers null
    (not NaN), derived labels as written (1 − 0.9 = 0.1)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ttbsense.writers.parquet import CROSSING_TYPES, Crossing, write_dataset

    roots = [write_dataset(tmp_path / name, [Crossing(0, "train", _short(name == "hanging"))])
             for name in ("healthy", "hanging")]
    for table in ("crossings.parquet", "sensors.parquet", "data/train-00000-of-00001.parquet"):
        healthy, hanging = (pq.read_table(root / table) for root in roots)
        assert healthy.schema.equals(hanging.schema), table
        for field in healthy.schema:
            t = field.type
            assert not (pa.types.is_null(t) or (pa.types.is_list(t) and pa.types.is_null(t.value_type))), \
                (table, field.name)
        both = pa.concat_tables([healthy, hanging])                  # the shared schema, no promotion
        assert both.num_rows == healthy.num_rows + hanging.num_rows
    crossings = pa.concat_tables([pq.read_table(root / "crossings.parquet") for root in roots])
    assert set(crossings.column_names) <= set(CROSSING_TYPES)        # every column has a declared type
    rows = crossings.to_pylist()
    assert rows[0]["damage_location_m"] is None and rows[0]["hanging_sleeper_min_gap_m"] is None
    assert rows[0]["hanging_sleeper_positions_m"] == []
    assert rows[1]["damage_severity"] == 0.1 and rows[1]["damage_extent_m"] == 1.5
    assert rows[1]["damage_location_m"] == 5.75 and rows[1]["hanging_sleeper_positions_m"] == [-1.8]
    assert rows[0]["speed_km_h"] == 120.0


def test_the_card_is_complete_and_describes_what_was_drawn(tmp_path):
    """Licence, pretty name, tags, one named split per config, and a description written from
    the crossings' own labels (not the recipe's prose)."""
    import json

    import pyarrow.parquet as pq

    from ttbsense.writers.parquet import CARD_KEY, Crossing, write_dataset

    root = write_dataset(tmp_path / "two", [Crossing(0, "train", _short(False)),
                                            Crossing(1, "test", _short(True))],
                         description="prose that may be out of date")
    readme = (root / "README.md").read_text()
    front = readme.split("---")[1]
    assert "license: cc-by-4.0" in front and 'pretty_name: "ttbsense dataset:' in front
    assert "  - structural-health-monitoring" in front
    assert "- split: crossings\n        path: crossings.parquet" in front
    assert "- split: sensors\n        path: sensors.parquet" in front
    assert "- split: train\n        path: data/train-?????-of-?????.parquet" in front and "split: test" in front
    card = json.loads(pq.read_schema(root / "crossings.parquet").metadata[CARD_KEY.encode()])
    drawn = card["drawn"]
    assert drawn.startswith("2 simulated crossings of Xia2003_50m (12 m) by Manchester_x1 at 120 km/h")
    assert "1 healthy, 1 with stiffness loss (severity 0.1; at 5.75 m)" in drawn
    assert "Hanging sleepers in 1 crossing (1 sleepers, gaps 1 mm)" in drawn
    assert drawn in readme and "Recipe note: prose that may be out of date" in readme


def test_a_sensor_named_like_a_section_channel_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    """`section0_disp` is the midspan channel of a one-span bridge: refused before simulating."""
    import ttbsense.simulation

    toml = tmp_path / "clash.toml"
    toml.write_text(SENSORLESS + '[[sensors.sensor]]\nid = "section0_disp"\nkind = "bridge_displacement"\n'
                    'preset = "LVDT"\nx_m = 6.0\n')
    monkeypatch.setattr(ttbsense.simulation, "simulate", lambda *a, **k: pytest.fail("simulated"))
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 2
    assert "section0_disp" in capsys.readouterr().err and not (tmp_path / "out").exists()
