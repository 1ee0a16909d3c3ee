"""Parquet datasets: written atomically, read back identically by pyarrow, polars and DuckDB."""

from __future__ import annotations

import json
import tomllib
from functools import lru_cache

import numpy as np
import pyarrow.parquet as pq
import pytest

from ttbsense.dataset import open_dataset
from ttbsense.errors import ScenarioError
from ttbsense.scenario import Scenario
from ttbsense.simulation import simulate
from ttbsense.writers.parquet import CARD_KEY, Crossing, write_dataset, write_fields


def scenario(speed_km_h, seed, damage=()):
    return Scenario.from_dict({
        "name": f"short_{speed_km_h}",
        "train": {"preset": "Manchester_x1", "speed_km_h": speed_km_h},
        "bridge": {"length_m": 12, "damage": list(damage)},
        "irregularity": {"psd": "FRA5", "seed": seed},
        "geometry": {"approach_length_m": 6, "after_length_m": 3},
        "sensors": {"layouts": ["drive_by", "bridge_shm"], "seed": seed},
    })


@lru_cache(maxsize=None)
def crossings():
    crack = [{"type": "crack", "x_m": 6.0, "depth_ratio": 0.3, "section_depth_m": 1.0}]
    return [Crossing(0, "train", simulate(scenario(120, 1))),
            Crossing(1, "train", simulate(scenario(100, 2, crack))),
            Crossing(2, "test", simulate(scenario(140, 3)))]


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return write_dataset(tmp_path_factory.mktemp("ds") / "short", crossings(), name="short test set",
                         shard_size=1)


def observation(c: Crossing, sensor: str):
    return {o.id: o for o in c.result.observations}[sensor]


def test_layout_card_and_metadata(root):
    files = sorted(p.name for p in (root / "data").glob("*.parquet"))
    assert files == ["test-00000-of-00001.parquet", "train-00000-of-00002.parquet", "train-00001-of-00002.parquet"]
    readme = (root / "README.md").read_text()
    assert readme.startswith("---\nlicense: cc-by-4.0\npretty_name:") and "path: data/train-?????-of-?????.parquet" in readme
    card = json.loads(pq.ParquetFile(root / "data" / files[0]).metadata.metadata[CARD_KEY.encode()])
    assert card["n_crossings"] == 3 and card["splits"] == {"train": 2, "test": 1}
    assert open_dataset(root).card == card


def test_signals_equal_the_in_memory_observations_pyarrow(root):
    d = open_dataset(root)
    ids = [s for s in d.sensors()["sensor_id"].to_pylist()]
    noisy, clean = d.signals(), d.signals(clean=True)
    for i, c in enumerate(crossings()):
        for s in ids:
            o = observation(c, s)
            n = len(o.noisy)
            np.testing.assert_array_equal(noisy[s][i, :n], o.noisy.astype(np.float32))
            np.testing.assert_array_equal(clean[s][i, :n], o.clean.astype(np.float32))
            assert np.isnan(noisy[s][i, n:]).all()                 # shorter crossings are padded
    t = d.table(columns=["crossing_id", "body_acc_n_samples", "body_acc_t0_s"])
    assert t["body_acc_n_samples"].to_pylist() == [len(observation(c, "body_acc").noisy) for c in crossings()]


def test_polars_and_duckdb_read_the_same_values(root):
    polars = pytest.importorskip("polars")
    duckdb = pytest.importorskip("duckdb")
    c1 = crossings()[1]
    df = open_dataset(root).polars("train").filter(polars.col("crossing_id") == 1).collect()
    np.testing.assert_array_equal(df["strain_L2"].to_numpy()[0][: len(observation(c1, "strain_L2").noisy)],
                                  observation(c1, "strain_L2").noisy.astype(np.float32))
    assert df["damage_type"][0] == "crack"
    t = duckdb.sql(f"SELECT crossing_id, bridge_acc_L2 FROM read_parquet('{root}/data/*.parquet') "
                   "ORDER BY crossing_id").to_arrow_table()
    for i, c in enumerate(crossings()):
        np.testing.assert_array_equal(np.asarray(t["bridge_acc_L2"][i].as_py(), np.float32),
                                      observation(c, "bridge_acc_L2").noisy.astype(np.float32))


def test_trimmed_signals_come_with_their_time_vectors(root):
    d = open_dataset(root)
    got = d.signals(["strain_L2", "body_acc", "gnss"], trim=True)
    for s, rec in got.items():
        assert list(rec.crossing_id) == [0, 1, 2]
        for i, c in enumerate(crossings()):
            o = observation(c, s)
            assert len(rec.t[i]) == len(rec.values[i]) == len(o.noisy)          # no padding, no NaN tail
            np.testing.assert_array_equal(rec.values[i], o.noisy.astype(np.float32))
            np.testing.assert_allclose(rec.t[i], o.t_s, rtol=0, atol=1e-9)      # t0 + k / rate
    lengths = {len(v) for v in got["strain_L2"].values}
    assert len(lengths) > 1                              # the crossings differ in length (speeds)
    clean = d.signals(["strain_L2"], trim=True, clean=True)["strain_L2"]
    np.testing.assert_array_equal(clean.values[1], observation(crossings()[1], "strain_L2").clean.astype(np.float32))


def test_sql_aggregates_over_a_signal_see_only_its_samples(root):
    """Variable-length lists: DuckDB's list_max (and polars' list.max) over a signal column equal
    numpy's max of the trimmed signal (a NaN pad would make DuckDB return NaN for every row)."""
    duckdb = pytest.importorskip("duckdb")
    polars = pytest.importorskip("polars")
    rows = duckdb.sql(f"SELECT crossing_id, list_max(strain_L2) AS m, len(strain_L2) AS n, "
                      f"strain_L2_n_samples AS k FROM read_parquet('{root}/data/*.parquet') "
                      "ORDER BY crossing_id").fetchall()
    trimmed = open_dataset(root).signals(["strain_L2"], trim=True)["strain_L2"]
    assert len(rows) == 3
    for (cid, m, n, k), v in zip(rows, trimmed.values):
        assert n == k == len(v) and np.isfinite(m)
        assert np.float32(m) == np.max(v)
    pl_max = open_dataset(root).polars().sort("crossing_id").select(polars.col("strain_L2").list.max()).collect()
    assert [np.float32(x) for x in pl_max["strain_L2"]] == [np.max(v) for v in trimmed.values]


def test_rows_place_the_crossing_in_space_and_time(root):
    """The first axle enters the bridge at (bridge start − x₀)/v; every axle's entry and exit
    equal the times its recorded position passes the bridge ends; fixed sensors' track x is the
    bridge start plus their bridge-local x."""
    t = open_dataset(root).table()
    sensors = {r["sensor_id"]: r for r in open_dataset(root).sensors().to_pylist()}
    for row, c in zip(t.to_pylist(), crossings()):
        r = c.result
        v = r.scenario.speed_m_s
        start, end = row["bridge_start_m"], row["bridge_end_m"]
        assert end - start == pytest.approx(r.infrastructure.layout.bridge_length_m, abs=1e-12)
        assert start == pytest.approx(r.infrastructure.layout.bridge_start_m, abs=1e-12)
        assert row["axle_enter_bridge_s"][0] == pytest.approx((start - r.x_front_m[0]) / v, rel=1e-12)
        x = np.hstack([veh.wheel_x_m for veh in r.vehicles])                  # (nt, axles) recorded
        for a in range(x.shape[1]):
            enter = np.interp(start, x[:, a], r.t_s)
            leave = np.interp(end, x[:, a], r.t_s)
            assert abs(row["axle_enter_bridge_s"][a] - enter) < 1e-9
            assert abs(row["axle_leave_bridge_s"][a] - leave) < 1e-9
        assert row["strain_L2_x_track_m"] == pytest.approx(start + sensors["strain_L2"]["x_bridge_m"], abs=1e-12)
        assert sensors["strain_L2"]["x_bridge_m"] == 6.0 and row["body_acc_x_track_m"] is None
        assert row["strain_L2_rate_hz"] == sensors["strain_L2"]["rate_hz"]
        assert (row["site_id"], row["state_id"], row["solve_id"], row["realisation"]) == \
            (0, row["crossing_id"], row["crossing_id"], 0)
    assert sensors["body_acc"]["carrier"] == "vehicle 0 body"
    assert sensors["axle_box_acc_w0"]["carrier"] == "vehicle 0 wheel 0"


def test_huggingface_datasets_finds_the_splits(root):
    datasets = pytest.importorskip("datasets")
    if not hasattr(datasets, "load_dataset"):          # the repo's own datasets/ folder, not HF
        pytest.skip("Hugging Face datasets is not installed")
    dd = datasets.load_dataset("parquet", data_dir=str(root))
    assert set(dd) == {"train", "test"} and dd["train"].num_rows == 2


def test_crossings_table_has_labels_seeds_and_the_scenario(root):
    t = open_dataset(root).crossings().to_pylist()
    assert [r["crossing_id"] for r in t] == [0, 1, 2]
    assert t[1]["damaged"] and t[1]["damage_type"] == "crack" and t[1]["damage_location_m"] == 6.0
    assert t[0]["irregularity_seed"] == 1 and t[2]["sensor_seed"] == 3 and t[2]["speed_km_h"] == 140
    for row, c in zip(t, crossings()):
        again = Scenario.from_dict(tomllib.loads(row["scenario_toml"]))
        assert again.digest() == row["scenario_hash"] == c.result.scenario.digest()


def test_sensors_table(root):
    s = {r["sensor_id"]: r for r in open_dataset(root).sensors().to_pylist()}
    assert s["strain_L2"]["unit"] == "m/m" and s["strain_L2"]["x_m"] == 6.0
    assert s["body_acc"]["rerun_entity_path"] == "/sensors/accel/body_acc"
    assert s["bridge_acc_L2"]["preset"] == "PCB_393B04" and s["bridge_acc_L2"]["rate_hz"] == 200.0


def test_a_crash_while_writing_leaves_no_partial_shard(tmp_path, monkeypatch):
    import ttbsense.writers.parquet as writer

    real = pq.write_table

    def broken(table, where, **kw):
        real(table.slice(0, 0), where, **kw)                   # something is on disk...
        raise OSError("disk full")                            # ...and then the write fails

    monkeypatch.setattr(writer.pq, "write_table", broken)
    with pytest.raises(OSError):
        write_dataset(tmp_path / "broken", crossings())
    left = [p.name for p in (tmp_path / "broken").rglob("*") if p.is_file()]
    assert left == ["ttbsense.json"]                       # only the marker, saying incomplete
    with pytest.raises(ScenarioError, match="incomplete.*Rerun"):
        open_dataset(tmp_path / "broken")


def test_full_field_export(tmp_path):
    r = crossings()[0].result
    t = pq.read_table(write_fields(r, tmp_path / "f.parquet"))
    u = t["bridge_disp_m"].combine_chunks().flatten().to_numpy().reshape(t.num_rows, -1)
    np.testing.assert_allclose(u, r.bridge.disp_m.T.astype(np.float32))
    assert json.loads(t.schema.metadata[b"ttbsense.bridge_x_m"]) == r.bridge.x_m.tolist()


def test_a_uri_root_goes_through_the_pyarrow_filesystem(tmp_path, root):
    from ttbsense.storage import Store

    uri = (tmp_path / "via uri").as_uri()                       # file:///…, the from_uri branch
    assert not Store(uri).is_local
    write_dataset(uri, crossings(), name="short test set", shard_size=1)
    files = sorted(p.relative_to(tmp_path / "via uri").as_posix() for p in (tmp_path / "via uri").rglob("*"))
    assert files == sorted(p.relative_to(root).as_posix() for p in root.rglob("*"))   # no .tmp left
    a, b = open_dataset(uri), open_dataset(root)
    assert a.card == b.card
    np.testing.assert_array_equal(a.signals(["bridge_acc_L2"])["bridge_acc_L2"], b.signals(["bridge_acc_L2"])["bridge_acc_L2"])
    assert a.polars().collect().height == 3
