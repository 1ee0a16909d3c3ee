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
    assert d.crossings().num_rows == recipe.sites * recipe.states_per_site * recipe.noise_realisations
    assert sorted(d.crossings()["crossing_id"].to_pylist()) == list(range(12))
    assert sum(d.card["splits"].values()) == 12
    m = pq.read_table(serial / campaign.MANIFEST).to_pylist()
    assert {r["status"] for r in m} == {"done"} and len(m) == 6


def test_a_finished_dataset_shows_globs_only_its_own_files(serial):
    """Campaign state lives in .campaign/ as *.pq: `**/*.parquet` (pathlib, polars, DuckDB) sees
    the data shards and the two metadata tables, and the signal shards share one schema."""
    polars = pytest.importorskip("polars")
    duckdb = pytest.importorskip("duckdb")
    seen = sorted(str(p.relative_to(serial)) for p in serial.glob("**/*.parquet"))
    assert seen == sorted(["crossings.parquet", "sensors.parquet"] + [f"data/{n}" for n in data_bytes(serial)])
    assert list((serial / ".campaign" / "parts").glob("*.pq"))            # kept for resumes
    assert "`.campaign/`" in (serial / "README.md").read_text()
    n = polars.scan_parquet(str(serial / "data" / "**" / "*.parquet")).select(polars.len()).collect().item()
    assert n == 12
    found = duckdb.sql(f"SELECT file FROM glob('{serial}/**/*.parquet')").fetchall()
    assert sorted(str(Path(f).relative_to(serial)) for (f,) in found) == seen


def test_rows_carry_site_state_solve_and_no_state_is_in_two_splits(serial):
    d = open_dataset(serial)
    t = d.table(columns=["crossing_id", "split", "site_id", "state_id", "solve_id", "realisation"]).to_pylist()
    assert [(r["solve_id"], r["realisation"]) for r in t] == [(i // 2, i % 2) for i in range(12)]
    splits = {}
    for r in t:
        splits.setdefault(r["state_id"], set()).add(r["split"])
    assert len(splits) == 6 and all(len(v) == 1 for v in splits.values())
    states = d.card["split_label_states"]
    assert states["test"]["healthy"]["states"] >= 1 and states["test"]["damaged"]["states"] >= 1
    assert sum(c["crossings"] for by in states.values() for c in by.values()) == 12
    c = d.crossings().to_pylist()
    again = np.random.SeedSequence(load_recipe(SMOKE).seed, spawn_key=c[5]["spawn_key"])
    assert c[5]["sensor_seed"] == int(again.generate_state(3, np.uint32)[2])   # solve 2, realisation 1


def test_noise_realisations_share_the_solve(serial):
    d = open_dataset(serial)
    clean, noisy = d.signals(["bridge_acc_L2"], clean=True)["bridge_acc_L2"], d.signals(["bridge_acc_L2"])["bridge_acc_L2"]
    np.testing.assert_array_equal(clean[0], clean[1])              # crossings 0 and 1 = solve 0
    assert not np.array_equal(noisy[0], noisy[1])


def test_process_pool_gives_byte_identical_data(serial, tmp_path):
    generate(load_recipe(SMOKE), tmp_path, workers=2, progress=False)
    assert data_bytes(tmp_path) == data_bytes(serial)


def test_other_seed_other_parameters_and_noise(serial, tmp_path):
    r = dataclasses.replace(load_recipe(SMOKE), seed=8)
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
    m = {r["solve"]: r for r in pq.read_table(tmp_path / campaign.MANIFEST).to_pylist()}
    assert m[1]["status"] == "failed" and "boom" in m[1]["error"]
    assert 2 not in open_dataset(tmp_path).crossings()["crossing_id"].to_pylist()   # solve 1 = ids 2, 3


BASE = {"train": {"preset": "Manchester_x1", "speed_km_h": 100}, "bridge": {"length_m": 12}}
DAMAGE = [{"type": "stiffness_loss", "probability": 0.6, "location_m": {"choice": [3.0, 6.0, 9.0]},
           "severity": {"choice": [0.1, 0.2, 0.3]}}]


def split_sets(tasks, level="state_id"):
    out = {}
    for t in tasks:
        out.setdefault(getattr(t, level), set()).update(t.splits)
    return out


def test_a_hold_out_on_a_per_pass_parameter_is_refused_and_no_state_spans_two_splits():
    rule = {"hold_out": "train.speed_km_h", "test": [140, 160]}
    params = {"train.speed_km_h": {"uniform": [80, 160]}, "environment.temperature_C": {"uniform": [0, 20]}}
    recipe = {"base": BASE, "sites": 2, "states_per_site": 20, "passes_per_state": 4, "seed": 1,
              "parameters": params, "damage": DAMAGE, "splits": rule}
    with pytest.raises(Exception, match=r"hold_out: got 'train.speed_km_h', drawn per pass.*state"):
        recipe_from_dict(recipe)
    per_state = {**params, "train.speed_km_h": {"uniform": [80, 160], "level": "state"}}
    tasks = plan(recipe_from_dict({**recipe, "parameters": per_state}))
    assert all(len(v) == 1 for v in split_sets(tasks).values())          # no state in two splits
    for t in tasks:
        assert (t.splits[0] == "test") == (t.scenario["train"]["speed_km_h"] >= 140)
    by_site = {**recipe, "parameters": {**params, "environment.temperature_C": {"uniform": [0, 20]}},
               "splits": {"hold_out": "environment.temperature_C", "test": [15, 20], "group": "site"}}
    with pytest.raises(Exception, match=r"drawn per state.*whole sites"):
        recipe_from_dict(by_site)
    sites = plan(recipe_from_dict({**recipe, "sites": 6, "splits": {"train": 0.5, "test": 0.5, "group": "site"}}))
    assert all(len(v) == 1 for v in split_sets(sites, "site_id").values())   # unseen bridges


def test_fraction_splits_are_stratified_and_meet_the_per_class_minimum():
    fractions = {"train": 0.7, "validation": 0.15, "test": 0.15}
    recipe = {"base": BASE, "sites": 1, "states_per_site": 270, "passes_per_state": 2, "seed": 4,
              "parameters": {"environment.temperature_C": {"uniform": [0, 20]}}, "damage": DAMAGE,
              "splits": {**fractions, "min_states_per_class": 10}}
    tasks = plan(recipe_from_dict(recipe))
    assert all(len(v) == 1 for v in split_sets(tasks).values())
    counts = campaign.state_counts(tasks)
    for name, frac in fractions.items():
        for label in ("healthy", "damaged"):
            assert counts[name][label] >= 10
    cells = {}
    for t in {t.state_id: t for t in tasks}.values():
        cells.setdefault(t.cell, {}).setdefault(t.splits[0], 0)
        cells[t.cell][t.splits[0]] += 1
    assert len(cells) == 10                              # healthy + 3 locations × 3 severities
    for cell, by in cells.items():                       # each cell split in proportion (±1 state)
        n = sum(by.values())
        for name, frac in fractions.items():
            assert abs(by.get(name, 0) - frac * n) <= 1.0 + 1e-9, (cell, by)
    small = {**recipe, "states_per_site": 12}
    with pytest.raises(Exception, match=r"recipe.splits: got states per split and label train: damaged \d+, "
                                        r"healthy \d+; .*at least min_states_per_class = 10.*short: .*validation"):
        plan(recipe_from_dict(small))


def test_a_nearest_neighbour_cannot_use_state_identity_to_carry_the_label():
    """Labels independent of the signals (shuffled over the states): a 1-NN on state-level
    features (here the state's own draws, identical for its passes) scores chance on the test
    split, because no state of the test split is in the training split. Assigning passes to splits
    one by one instead lets the 1-NN recognise the state and score far above chance."""
    recipe = recipe_from_dict({"base": BASE, "sites": 1, "states_per_site": 300, "passes_per_state": 4,
                               "seed": 11, "parameters": {"environment.temperature_C": {"uniform": [-10, 30]},
                                                          "bridge.overrides.damping_ratio": {"uniform": [0.01, 0.03],
                                                                                             "level": "state"}},
                               "splits": {"train": 0.7, "test": 0.3, "min_states_per_class": 0}})
    tasks = plan(recipe)
    rng = np.random.default_rng(0)
    label_of_state = dict(enumerate(rng.integers(0, 2, 300)))          # shuffled at state level
    X = np.array([[t.scenario["environment"]["temperature_C"], 1e3 * t.scenario["bridge"]["overrides"]["damping_ratio"]]
                  for t in tasks])
    y = np.array([label_of_state[t.state_id] for t in tasks])

    def one_nn_accuracy(split):
        tr, te = split == "train", split == "test"
        d = ((X[te, None, :] - X[None, tr, :]) ** 2).sum(-1)
        return float(np.mean(y[tr][d.argmin(1)] == y[te])), int(te.sum())

    acc, n = one_nn_accuracy(np.array([t.splits[0] for t in tasks]))
    # chance is 0.5; the test split holds ~90 independent states (360 passes): 3 σ ≈ 0.16
    assert abs(acc - 0.5) < 3 * np.sqrt(0.25 / 90), acc
    leaky = np.where(rng.random(len(tasks)) < 0.3, "test", "train")     # passes split one by one
    assert one_nn_accuracy(leaky)[0] > 0.9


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


def test_sites_states_and_passes_draw_their_own_parameters():
    base = {"train": {"preset": "Manchester_x1", "speed_km_h": 100}, "bridge": {"length_m": 12},
            "irregularity": {"psd": "FRA5"}}
    r = recipe_from_dict({"base": base, "sites": 2, "states_per_site": 3, "passes_per_state": 4, "seed": 3,
                          "parameters": {"train.speed_km_h": {"uniform": [80, 160]},
                                         "bridge.length_m": {"uniform": [10, 14]},
                                         "environment.temperature_C": {"uniform": [-10, 30]},
                                         "track.overrides.pad_stiffness_N_m": {"uniform": [1e8, 2e8],
                                                                               "level": "state"}},
                          "damage": [{"type": "stiffness_loss", "probability": 0.5,
                                      "location_m": {"uniform": [2, 8]}, "severity": 0.2}],
                          "splits": {"train": 0.5, "test": 0.5, "min_states_per_class": 0}})
    tasks = plan(r)
    assert len(tasks) == 24 and [t.solve for t in tasks] == list(range(24))
    assert [t.site_id for t in tasks] == [0] * 12 + [1] * 12
    assert [t.state_id for t in tasks] == [s for s in range(6) for _ in range(4)]
    by = lambda key, ts: {repr(_get(t.scenario, key)) for t in ts}
    for site in (tasks[:12], tasks[12:]):
        assert len(by("bridge.length_m", site)) == 1 and len(by("irregularity.seed", site)) == 1
        assert len(by("environment.temperature_C", site)) == 3
    for s in range(6):
        state = tasks[4 * s:4 * s + 4]
        for key in ("environment.temperature_C", "track.overrides.pad_stiffness_N_m", "bridge.damage"):
            assert len(by(key, state)) == 1, key
        assert len({t.splits for t in state}) == 1
        assert len(by("train.speed_km_h", state)) == 4 and len({t.sensor_seeds for t in state}) == 4
    assert len(by("bridge.length_m", tasks)) == 2 and len(by("irregularity.seed", tasks)) == 2
    assert len(by("track.overrides.pad_stiffness_N_m", tasks)) == 6
    t = tasks[7]                                   # site 0, state 1, pass 3: the spawn key says so
    again = np.random.SeedSequence(3, spawn_key=t.spawn_key)
    assert t.spawn_key == (0, 2, 4)
    assert t.sensor_seeds == tuple(int(x) for x in again.generate_state(2, np.uint32)[1:])


def _get(data, dotted):
    for k in dotted.split("."):
        data = data.get(k, {}) if isinstance(data, dict) else data
    return data


def test_old_recipe_keys_keep_working_or_say_how_to_migrate():
    base = {"train": {"preset": "Manchester_x1", "speed_km_h": 100}, "bridge": {"length_m": 12}}
    with pytest.raises(Exception, match=r"recipe.trains_per_state: .*passes_per_state = 4"):
        recipe_from_dict({"base": base, "crossings": 10, "trains_per_state": 4})
    old = plan(recipe_from_dict({"base": base, "crossings": 10, "passes_per_state": 4,
                                 "parameters": {"bridge.length_m": {"uniform": [10, 14]}}}))
    assert [t.state_id for t in old] == [0] * 4 + [1] * 4 + [2] * 2        # each state its own site
    assert [t.site_id for t in old] == [t.state_id for t in old]
    assert len({t.scenario["bridge"]["length_m"] for t in old}) == 3
    with pytest.raises(Exception, match=r"recipe.passes_per_state: got 0"):
        recipe_from_dict({"base": base, "passes_per_state": 0})
    with pytest.raises(Exception, match=r"recipe.crossings: got 5 with sites = 2"):
        recipe_from_dict({"base": base, "crossings": 5, "sites": 2})


def test_crossings_of_one_state_reuse_the_model_and_equal_separate_runs():
    from ttbsense.scenario import Scenario
    from ttbsense.simulation import CrossingRunner, simulate

    r = dataclasses.replace(load_recipe(SMOKE), crossings=3, passes_per_state=3, splits={"train": 1.0})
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
    assert f"/bucket/smoke/{campaign.MANIFEST}" in names and "/bucket/smoke/README.md" in names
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
    zipped = recipe_from_dict({"base": base, "sampling": "zip", "passes_per_state": 2,
                               "parameters": {"bridge.length_m": {"grid": [10.0, 10.0, 14.0]},
                                              "environment.temperature_C": {"uniform": [0, 20]},
                                              "train.speed_km_h": {"grid": [80, 100, 120]}}})
    tasks = plan(zipped)
    assert [(t.scenario["bridge"]["length_m"], t.scenario["train"]["speed_km_h"]) for t in tasks] == \
        [(10.0, 80), (10.0, 100), (14.0, 120)]
    temps = [t.scenario["environment"]["temperature_C"] for t in tasks]
    assert temps[0] == temps[1] != temps[2]                      # the random part is per state
    mixed = recipe_from_dict({"base": base, "sampling": "zip", "passes_per_state": 2,
                              "parameters": {"bridge.length_m": {"grid": [10.0, 12.0]},
                                             "train.speed_km_h": {"grid": [80, 100]}}})
    with pytest.raises(Exception, match=r"'bridge.length_m'.*within one site"):
        plan(mixed)


def test_a_failed_train_does_not_spoil_the_rest_of_its_state(tmp_path, monkeypatch):
    import ttbsense.solver.crossing as coupled

    real, calls = coupled.check_divergence, {"n": 0}

    def fails_once(*args):
        calls["n"] += 1
        if calls["n"] == 1:
            raise coupled.SolverDivergenceError("injected")
        return real(*args)

    monkeypatch.setattr(coupled, "check_divergence", fails_once)
    r = dataclasses.replace(load_recipe(SMOKE), crossings=3, passes_per_state=3, shard_size=3,
                            splits={"train": 1.0})
    summary = generate(r, tmp_path, workers=1, progress=False)
    m = {row["solve"]: row for row in pq.read_table(tmp_path / campaign.MANIFEST).to_pylist()}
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
    old = pq.read_table(tmp_path / campaign.MANIFEST).drop(["part"])   # an older version's manifest
    pq.write_table(old, tmp_path / campaign.MANIFEST)
    summary = generate(load_recipe(SMOKE), tmp_path, workers=1, progress=False)
    assert summary["failed"] == 0 and "part" in pq.read_table(tmp_path / campaign.MANIFEST).column_names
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


def test_inspect_prints_split_by_label_state_counts(serial, capsys):
    from ttbsense.cli import main

    assert main(["inspect", str(serial)]) == 0
    out = capsys.readouterr().out.splitlines()
    head = next(i for i, line in enumerate(out) if line.startswith("split "))
    assert out[head].split() == ["split", "healthy", "states", "damaged", "states", "healthy", "crossings",
                                 "damaged", "crossings", "sites"]
    rows = {line.split()[0]: [int(x) for x in line.split()[1:]] for line in out[head + 1:head + 3]}
    states = open_dataset(serial).card["split_label_states"]
    for split, (h, d, hc, dc, sites) in rows.items():
        assert (h, d) == (states[split]["healthy"]["states"], states[split]["damaged"]["states"])
        assert (hc, dc, sites) == (states[split]["healthy"]["crossings"], states[split]["damaged"]["crossings"], 1)
    assert any(line.startswith("damage location_m, severity") for line in out)
