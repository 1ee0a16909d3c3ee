"""Campaigns: reproducible from the seed, the same whichever executor, resumable, fault tolerant."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import ttbsense.campaign as campaign
from ttbsense.campaign import generate, load_recipe, plan, recipe_from_dict
from ttbsense.dataset import open_dataset

SMOKE = Path(__file__).parents[1] / "datasets" / "smoke.toml"


def data_bytes(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((root / "data").glob("*.parquet"))}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    root = tmp_path_factory.mktemp("serial")
    generate(load_recipe(SMOKE), root, workers=1, progress=False)
    return root


def test_smoke_recipe_writes_a_complete_dataset(serial):
    d = open_dataset(serial)
    recipe = load_recipe(SMOKE)
    assert d.crossings().num_rows == recipe.crossings * recipe.noise_realisations
    assert sorted(d.crossings()["crossing_id"].to_pylist()) == list(range(12))
    assert sum(d.card["splits"].values()) == 12
    m = pq.read_table(serial / "manifest.parquet").to_pylist()
    assert {r["status"] for r in m} == {"done"} and len(m) == 6


def test_noise_realisations_share_the_solve(serial):
    d = open_dataset(serial)
    clean, noisy = d.signals(["bridge_acc_L2"], clean=True)["bridge_acc_L2"], d.signals(["bridge_acc_L2"])["bridge_acc_L2"]
    np.testing.assert_array_equal(clean[0], clean[1])              # crossings 0 and 1 = solve 0
    assert not np.array_equal(noisy[0], noisy[1])


def test_process_pool_gives_byte_identical_data(serial, tmp_path):
    generate(load_recipe(SMOKE), tmp_path, workers=2, progress=False)
    assert data_bytes(tmp_path) == data_bytes(serial)


def test_other_seed_other_parameters_and_noise(serial, tmp_path):
    r = dataclasses.replace(load_recipe(SMOKE), seed=8, crossings=2)
    a, b = plan(load_recipe(SMOKE)), plan(r)
    assert a[0].scenario["train"]["speed_km_h"] != b[0].scenario["train"]["speed_km_h"]
    assert a[0].sensor_seeds != b[0].sensor_seeds


def test_kill_and_resume_completes_without_duplicates(serial, tmp_path, monkeypatch):
    real = campaign._write_manifest
    calls = {"n": 0}

    def dies_after_first_shard(root, rows):
        real(root, rows)
        calls["n"] += 1
        if calls["n"] == 1:
            raise KeyboardInterrupt                           # killed between shards

    monkeypatch.setattr(campaign, "_write_manifest", dies_after_first_shard)
    with pytest.raises(KeyboardInterrupt):
        generate(load_recipe(SMOKE), tmp_path, workers=1, progress=False)
    monkeypatch.setattr(campaign, "_write_manifest", real)
    ran = []
    original = campaign.run_task
    monkeypatch.setattr(campaign, "run_task", lambda t, runner=None: ran.append(t.solve) or original(t, runner))
    generate(load_recipe(SMOKE), tmp_path, workers=1, progress=False)
    assert sorted(ran) == [2, 3, 4, 5]                        # the first shard was not redone
    ids = open_dataset(tmp_path).crossings()["crossing_id"].to_pylist()
    assert sorted(ids) == list(range(12)) and len(set(ids)) == 12
    assert data_bytes(tmp_path) == data_bytes(serial)


def test_a_failing_crossing_is_recorded_not_fatal(tmp_path, monkeypatch):
    original = campaign.run_task

    def flaky(task, runner=None):
        return "RuntimeError: boom" if task.solve == 1 else original(task, runner)

    monkeypatch.setattr(campaign, "run_task", flaky)
    summary = generate(load_recipe(SMOKE), tmp_path, workers=1, progress=False)
    assert summary["failed"] == 1
    m = {r["solve"]: r for r in pq.read_table(tmp_path / "manifest.parquet").to_pylist()}
    assert m[1]["status"] == "failed" and "boom" in m[1]["error"]
    assert 2 not in open_dataset(tmp_path).crossings()["crossing_id"].to_pylist()   # solve 1 = ids 2, 3


def test_split_fractions_and_hold_out():
    base = {"train": {"preset": "Manchester_x1", "speed_km_h": 100}, "bridge": {"length_m": 12}}
    r = recipe_from_dict({"base": base, "crossings": 2000, "seed": 1,
                          "parameters": {"train.speed_km_h": {"uniform": [80, 160]}},
                          "splits": {"train": 0.7, "validation": 0.2, "test": 0.1}})
    splits = [t.splits[0] for t in plan(r)]
    for name, frac in (("train", 0.7), ("validation", 0.2), ("test", 0.1)):
        assert abs(splits.count(name) / len(splits) - frac) < 0.03
    held = recipe_from_dict({"base": base, "crossings": 300, "seed": 1,
                             "parameters": {"train.speed_km_h": {"uniform": [80, 160]}},
                             "splits": {"hold_out": "train.speed_km_h", "test": [140, 160]}})
    for t in plan(held):
        assert (t.splits[0] == "test") == (t.scenario["train"]["speed_km_h"] >= 140)


def test_recipe_errors_are_reported_before_any_work(tmp_path):
    with pytest.raises(Exception, match=r"unknown key 'crossing'.*Did you mean 'crossings'"):
        recipe_from_dict({"base": {}, "crossing": 3})
    bad = recipe_from_dict({"base": {"train": {"preset": "Manchester_x1", "speed_km_h": 100}},
                            "parameters": {"bridge.length_m": {"uniform": [-5, -1]}}})
    with pytest.raises(Exception, match=r"crossing 0: .*length_m"):
        generate(bad, tmp_path, progress=False)
    assert not (tmp_path / "data").exists()


def test_dask_local_cluster_gives_the_same_rows(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False) as cluster:
        generate(load_recipe(SMOKE), tmp_path, scheduler=cluster.scheduler_address, progress=False)
    assert data_bytes(tmp_path) == data_bytes(serial)


@pytest.mark.parametrize("path", sorted((Path(__file__).parents[1] / "datasets").glob("*.toml")),
                         ids=lambda p: p.stem)
def test_shipped_recipes_validate(path):
    recipe = load_recipe(path)
    info = campaign.validate(recipe, plan(recipe))
    assert info["crossings"] == recipe.crossings * recipe.noise_realisations
    assert info["estimated_bytes"] > 0


def test_trains_of_a_bridge_state_share_its_parameters_and_draw_their_own():
    base = {"train": {"preset": "Manchester_x1", "speed_km_h": 100}, "bridge": {"length_m": 12},
            "irregularity": {"psd": "FRA5"}}
    r = recipe_from_dict({"base": base, "crossings": 10, "seed": 3, "trains_per_state": 4,
                          "parameters": {"train.speed_km_h": {"uniform": [80, 160]},
                                         "environment.temperature_C": {"uniform": [-10, 30]}},
                          "damage": [{"type": "stiffness_loss", "probability": 0.5,
                                      "location_m": {"uniform": [2, 10]}, "severity": 0.2}],
                          "splits": {"train": 0.5, "test": 0.5}})
    tasks = plan(r)
    assert len(tasks) == 10
    for state in (tasks[0:4], tasks[4:8], tasks[8:10]):
        env = {t.scenario["environment"]["temperature_C"] for t in state}
        dmg = {repr(t.scenario["bridge"].get("damage")) for t in state}
        assert len(env) == 1 and len(dmg) == 1 and len({t.splits[0] for t in state}) == 1
        assert len({t.scenario["train"]["speed_km_h"] for t in state}) == len(state)
        assert len({t.scenario["irregularity"].get("seed") for t in state}) == len(state)
    assert len({t.scenario["environment"]["temperature_C"] for t in tasks}) == 3
    with pytest.raises(Exception, match=r"recipe.trains_per_state: got 0"):
        recipe_from_dict({"base": base, "trains_per_state": 0})


def test_crossings_of_one_state_reuse_the_model_and_equal_separate_runs():
    from ttbsense.scenario import Scenario
    from ttbsense.simulation import CrossingRunner, simulate

    r = dataclasses.replace(load_recipe(SMOKE), crossings=3, trains_per_state=3)
    scenarios = [Scenario.from_dict(t.scenario) for t in plan(r)]
    runner = CrossingRunner()
    shared = [runner.run(sc) for sc in scenarios]
    assert shared[1].infrastructure is shared[0].infrastructure                 # built once
    assert len({round(sc.speed_m_s, 6) for sc in scenarios}) == 3              # different trains
    for a, sc in zip(shared, scenarios):
        b = simulate(sc)
        np.testing.assert_array_equal(a.bridge.accel_m_s2, b.bridge.accel_m_s2)
        np.testing.assert_array_equal(a.bridge.static_bending_moment_Nm, b.bridge.static_bending_moment_Nm)
        np.testing.assert_array_equal(a.vehicles[0].contact_force_N, b.vehicles[0].contact_force_N)


def test_campaign_writes_to_a_non_local_filesystem_and_reads_back(serial):
    """An fsspec in-memory filesystem seen through pyarrow stands in for an object store: the
    campaign writes no local files, the data equal the local run's and the reader opens it."""
    fsspec = pytest.importorskip("fsspec")
    from pyarrow.fs import FSSpecHandler, PyFileSystem

    memory = fsspec.filesystem("memory")
    fs = PyFileSystem(FSSpecHandler(memory))
    root = (fs, "/bucket/smoke")
    generate(load_recipe(SMOKE), root, workers=1, progress=False, recordings=1)
    names = sorted(p for p in memory.find("/bucket/smoke"))
    assert "/bucket/smoke/manifest.parquet" in names and "/bucket/smoke/README.md" in names
    assert "/bucket/smoke/recordings/crossing-00000.rrd" in names
    assert not [n for n in names if n.endswith(".tmp")]                   # staged, then moved
    remote = {n.rsplit("/", 1)[1]: memory.cat_file(n) for n in names if "/data/" in n}
    assert remote == data_bytes(serial)
    d = open_dataset(root)
    assert d.crossings().num_rows == 12 and d.card["splits"] == open_dataset(serial).card["splits"]
    np.testing.assert_array_equal(d.signals(["bridge_acc_L2"])["bridge_acc_L2"],
                                  open_dataset(serial).signals(["bridge_acc_L2"])["bridge_acc_L2"])
    memory.rm("/bucket", recursive=True)


def test_grid_and_zip_sampling_over_a_bridge_key():
    base = {"train": {"preset": "Manchester_x1", "speed_km_h": 100}, "bridge": {"length_m": 12}}
    grid = recipe_from_dict({"base": base, "sampling": "grid",
                             "parameters": {"bridge.length_m": {"grid": [10.0, 12.0]},
                                            "train.speed_km_h": {"grid": [80, 100, 120]}}})
    points = [(t.scenario["bridge"]["length_m"], t.scenario["train"]["speed_km_h"]) for t in plan(grid)]
    assert points == [(a, b) for a in (10.0, 12.0) for b in (80, 100, 120)]
    zipped = recipe_from_dict({"base": base, "sampling": "zip", "trains_per_state": 2,
                               "parameters": {"bridge.length_m": {"grid": [10.0, 12.0, 14.0]},
                                              "environment.temperature_C": {"uniform": [0, 20]},
                                              "train.speed_km_h": {"grid": [80, 100, 120]}}})
    tasks = plan(zipped)
    assert [(t.scenario["bridge"]["length_m"], t.scenario["train"]["speed_km_h"]) for t in tasks] == \
        [(10.0, 80), (12.0, 100), (14.0, 120)]
    temps = [t.scenario["environment"]["temperature_C"] for t in tasks]
    assert temps[0] == temps[1] != temps[2]                      # the random part is per state


def test_a_failed_train_does_not_spoil_the_rest_of_its_state(tmp_path, monkeypatch):
    import ttbsense.solver.coupled as coupled

    real, calls = coupled._check_divergence, {"n": 0}

    def fails_once(*args):
        calls["n"] += 1
        if calls["n"] == 1:
            raise coupled.SolverDivergenceError("injected")
        return real(*args)

    monkeypatch.setattr(coupled, "_check_divergence", fails_once)
    r = dataclasses.replace(load_recipe(SMOKE), crossings=3, trains_per_state=3, shard_size=3)
    summary = generate(r, tmp_path, workers=1, progress=False)
    m = {row["solve"]: row for row in pq.read_table(tmp_path / "manifest.parquet").to_pylist()}
    assert summary["failed"] == 1 and m[0]["status"] == "failed" and "injected" in m[0]["error"]
    assert m[1]["status"] == m[2]["status"] == "done"


def test_resume_with_another_shard_layout_gives_the_same_data(serial, tmp_path):
    generate(dataclasses.replace(load_recipe(SMOKE), shard_size=4), tmp_path, workers=1, progress=False)
    generate(load_recipe(SMOKE), tmp_path, workers=1, progress=False)        # shard_size 2
    ids = open_dataset(tmp_path).crossings()["crossing_id"].to_pylist()
    assert sorted(ids) == list(range(12))
    assert data_bytes(tmp_path) == data_bytes(serial)                    # stale files removed


def test_a_manifest_without_parts_is_redone(serial, tmp_path):
    generate(load_recipe(SMOKE), tmp_path, workers=1, progress=False)
    old = pq.read_table(tmp_path / "manifest.parquet").drop(["part"])   # an older version's manifest
    pq.write_table(old, tmp_path / "manifest.parquet")
    summary = generate(load_recipe(SMOKE), tmp_path, workers=1, progress=False)
    assert summary["failed"] == 0 and "part" in pq.read_table(tmp_path / "manifest.parquet").column_names
    assert data_bytes(tmp_path) == data_bytes(serial)


def test_campaign_solves_skip_the_quasi_static_fields_and_nothing_else():
    from ttbsense.scenario import Scenario
    from ttbsense.simulation import CrossingRunner

    sc = Scenario.from_dict({**plan(load_recipe(SMOKE))[0].scenario, "output": {"sections_m": [6.0]}})
    full, lean = CrossingRunner().run(sc), CrossingRunner().run(sc, quasi_static=False)
    assert lean.bridge.static_disp_m is None and lean.sections[0].static_bending_moment_Nm is None
    np.testing.assert_array_equal(lean.bridge.accel_m_s2, full.bridge.accel_m_s2)
    np.testing.assert_array_equal(lean.sections[0].bending_moment_Nm, full.sections[0].bending_moment_Nm)
    for a, b in zip(lean.observations, full.observations):
        np.testing.assert_array_equal(a.clean, b.clean)
    assert lean.summary()["bridge"]["static_disp_min_m"] is None
    assert full.summary()["bridge"]["static_disp_min_m"] < 0
