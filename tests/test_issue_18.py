"""Issue 18: nothing lost (owned dataset folders), nothing escapes (names that become paths),
every error clear (one line from the command line, before any work)."""

from __future__ import annotations

import dataclasses
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

import ttbsense.campaign as campaign
from ttbsense.campaign import generate, load_recipe
from ttbsense.cli import main
from ttbsense.dataset import open_dataset
from ttbsense.errors import ScenarioError
from ttbsense.ownership import LOCK, MARKER

ROOT = Path(__file__).parents[1]
SMOKE = ROOT / "datasets" / "smoke.toml"


def small(**changes):
    """The smoke recipe cut to 2 solves (4 crossings) in 1 shard: a few seconds a run."""
    return dataclasses.replace(load_recipe(SMOKE), **{"crossings": 2, **changes})


def data_bytes(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((root / "data").glob("*.parquet"))}


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """A finished dataset of `small()` and its files' bytes."""
    root = tmp_path_factory.mktemp("done")
    generate(small(), root, progress=False)
    return root


# ---- 1. a dataset folder is owned -------------------------------------------------------------

def test_a_foreign_folder_is_refused_and_left_intact(tmp_path, capsys):
    (tmp_path / "data").mkdir()
    mine = {tmp_path / "data" / "my_measurements.parquet": b"PAR1 user data",
            tmp_path / "README.md": b"# my notes\n"}
    for p, b in mine.items():
        p.write_bytes(b)
    code = main(["generate", str(SMOKE), "--out", str(tmp_path), "--workers", "1", "--no-progress"])
    err = capsys.readouterr().err
    assert code != 0
    assert "not a ttbsense dataset" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert {p: p.read_bytes() for p in mine} == mine
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["README.md", "data", "my_measurements.parquet"]
    with pytest.raises(ScenarioError, match="not a ttbsense dataset"):          # the Python API too
        generate(small(), tmp_path, progress=False, restart=True)


def test_out_that_is_a_file_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["generate", str(SMOKE), "--out", str(tmp_path / "f"), "--workers", "1",
                 "--no-progress"]) != 0
    err = capsys.readouterr().err
    assert "is a file" in err and "Traceback" not in err
    assert (tmp_path / "f").read_text() == "x"


def test_a_resume_with_another_recipe_is_refused_and_restart_starts_over(done, tmp_path):
    root = tmp_path / "d"
    generate(small(), root, progress=False)
    (root / "data" / "mine.csv").write_text("keep")
    (root / "notes.txt").write_text("keep")
    marker = json.loads((root / MARKER).read_text())
    assert marker["complete"] and len(marker["fingerprint"]) == 64
    for other in (small(seed=8), small(noise_realisations=3),
                  small(base={**small().base, "sensors": {"layouts": ["drive_by"]}})):
        with pytest.raises(ScenarioError, match=r"cannot be resumed.*another recipe.*--restart"):
            generate(other, root, progress=False)
    assert data_bytes(root) == data_bytes(done)                              # untouched
    generate(small(seed=8), root, progress=False, restart=True)
    assert (root / "data" / "mine.csv").read_text() == "keep" and (root / "notes.txt").read_text() == "keep"
    assert data_bytes(root) != data_bytes(done)
    seeds = set(open_dataset(root).crossings()["sensor_seed"].to_pylist())
    assert seeds.isdisjoint(open_dataset(done).crossings()["sensor_seed"].to_pylist())
    generate(small(), root, progress=False, restart=True)                    # and back: same bytes
    assert data_bytes(root) == data_bytes(done)


def test_the_same_recipe_resumes_whatever_the_shard_size(done, tmp_path):
    generate(small(shard_size=1), tmp_path, progress=False)
    generate(small(), tmp_path, progress=False)
    assert data_bytes(tmp_path) == data_bytes(done)


def test_a_second_run_into_a_busy_folder_is_refused(tmp_path, capsys):
    tmp_path.mkdir(exist_ok=True)
    (tmp_path / LOCK).write_text(json.dumps({"pid": os.getpid(), "hostname": socket.gethostname()}))
    with pytest.raises(ScenarioError, match=r"being written by another run \(pid \d+"):
        generate(small(), tmp_path, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == [LOCK]              # nothing else written
    assert main(["generate", str(SMOKE), "--out", str(tmp_path), "--workers", "1", "--no-progress"]) == 2
    assert "another run" in capsys.readouterr().err


def test_a_stale_lock_of_a_killed_run_is_taken_over(done, tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / LOCK).write_text(json.dumps({"pid": dead.pid, "hostname": socket.gethostname()}))
    generate(small(), tmp_path, progress=False)
    assert data_bytes(tmp_path) == data_bytes(done) and not (tmp_path / LOCK).exists()


def test_two_runs_at_once_one_is_refused(tmp_path):
    """Two processes into one folder: exactly one writes it, the other exits with an error."""
    code = ("import sys; from ttbsense.cli import main; sys.exit(main(['generate', sys.argv[1], '--out', "
            "sys.argv[2], '--workers', '1', '--no-progress']))")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    runs = [subprocess.Popen([sys.executable, "-c", code, str(SMOKE), str(tmp_path)], env=env,
                             stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True) for _ in range(2)]
    outcomes = sorted((r.wait(timeout=600), r.stderr.read()) for r in runs)
    assert outcomes[0][0] == 0 and outcomes[1][0] == 2, outcomes
    assert "another run" in outcomes[1][1] and "Traceback" not in outcomes[1][1]
    assert open_dataset(tmp_path).crossings().num_rows == 12


def test_an_interrupted_dataset_is_flagged_until_resumed(done, tmp_path, monkeypatch, capsys):
    real = campaign._finish

    def disk_full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(campaign, "_finish", disk_full)
    with pytest.raises(OSError):
        generate(small(), tmp_path, progress=False)
    with pytest.raises(ScenarioError, match=r"incomplete.*Rerun the same `ttbsense generate"):
        open_dataset(tmp_path)
    assert (tmp_path / campaign.MANIFEST).exists() and json.loads((tmp_path / MARKER).read_text())["complete"] is False
    monkeypatch.setattr(campaign, "_finish", real)
    generate(small(), tmp_path, progress=False)                            # resumes and completes
    assert open_dataset(tmp_path).crossings().num_rows == 4
    assert data_bytes(tmp_path) == data_bytes(done)


def test_inspect_flags_an_incomplete_dataset(done, tmp_path, capsys):
    import shutil

    shutil.copytree(done, tmp_path / "d")
    marker = json.loads((tmp_path / "d" / MARKER).read_text())
    (tmp_path / "d" / MARKER).write_text(json.dumps({**marker, "complete": False}))
    assert main(["inspect", str(tmp_path / "d")]) == 1
    out = capsys.readouterr()
    assert "4 crossings" in out.out and "incomplete" in out.err and "Rerun" in out.err


@pytest.mark.parametrize("damaged", [".campaign/manifest.pq", ".campaign/parts/signals-000000.pq",
                                     ".campaign/parts/labels-000000.pq"])
def test_a_truncated_state_file_heals_on_resume(done, tmp_path, damaged):
    generate(small(), tmp_path, progress=False)
    f = tmp_path / damaged
    f.write_bytes(f.read_bytes()[:100])
    summary = generate(small(), tmp_path, progress=False)
    assert summary["failed"] == 0
    assert pq.read_metadata(f).num_rows > 0
    assert data_bytes(tmp_path) == data_bytes(done)


def test_write_dataset_removes_its_own_stale_shards_and_keeps_foreign_files(tmp_path):
    from ttbsense.writers.parquet import Crossing, write_dataset
    from ttbsense.simulation import simulate
    from ttbsense.scenario import Scenario

    sc = Scenario.from_dict({"train": {"preset": "Manchester_x1", "speed_km_h": 120},
                             "bridge": {"length_m": 8}, "geometry": {"approach_length_m": 3, "after_length_m": 2},
                             "solver": {"max_frequency_hz": 100},
                             "sensors": {"sensor": [{"id": "a", "kind": "bridge_accelerometer", "x_m": 4.0}]}})
    r = simulate(sc)
    write_dataset(tmp_path, [Crossing(i, "train", r) for i in range(3)], shard_size=1)
    assert len(data_bytes(tmp_path)) == 3
    (tmp_path / "data" / "mine.parquet").write_bytes(b"keep")
    write_dataset(tmp_path, [Crossing(0, "train", r)], shard_size=1)
    assert sorted(data_bytes(tmp_path)) == ["mine.parquet", "train-00000-of-00001.parquet"]
    assert open_dataset(tmp_path).crossings().num_rows == 1
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "x.txt").write_text("mine")
    with pytest.raises(ScenarioError, match="not a ttbsense dataset"):
        write_dataset(foreign, [Crossing(0, "train", r)])
    assert [p.name for p in foreign.iterdir()] == ["x.txt"]


# ---- 2. names that become paths -------------------------------------------------------------

BASE = {"train": {"preset": "Manchester_x1", "speed_km_h": 120}}


@pytest.mark.parametrize("name", ["../../x", "/tmp/abs", "a/b", "..", ".hidden", "c:\\x", "a\x00b", "", "x" * 200])
def test_a_scenario_name_that_would_leave_the_folder_is_refused(name, tmp_path, capsys):
    from ttbsense.scenario import Scenario

    with pytest.raises(ScenarioError, match=r"name: got .*allowed: a file name"):
        Scenario.from_dict({**BASE, "name": name})
    if "\x00" in name:
        return                                          # TOML strings cannot hold NUL
    f = tmp_path / "s.toml"
    f.write_text(f"name = {json.dumps(name)}\n[train]\npreset = 'Manchester_x1'\nspeed_km_h = 120\n")
    out = tmp_path / "deep" / "out"
    for argv in (["run", str(f), "--out", str(out)], ["plot", str(f), "--out", str(out)]):
        assert main(argv) == 2
        assert "name: got" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["s.toml"]


def test_a_recipe_name_or_split_name_that_would_leave_the_folder_is_refused(tmp_path):
    from ttbsense.campaign import recipe_from_dict

    for bad, key in (({"name": "../../x"}, "recipe.name"), ({"splits": {"../../evil": 1.0}}, "recipe.splits"),
                     ({"splits": {"/abs": 0.5, "b": 0.5}}, "recipe.splits"),
                     ({"splits": {"hold_out": "train.speed_km_h", "../t": [1, 2]}}, "recipe.splits")):
        with pytest.raises(ScenarioError, match=rf"{key}: got '[^']*'; allowed: a file name"):
            recipe_from_dict({"base": BASE, **bad})


def test_write_dataset_refuses_a_split_name_that_is_a_path(tmp_path):
    from ttbsense.writers.parquet import Crossing, write_dataset

    with pytest.raises(ScenarioError, match=r"split: got '../../evil'"):
        write_dataset(tmp_path / "d", [Crossing(0, "../../evil", None)])
    assert list(tmp_path.iterdir()) == []


# ---- 3. every error clear, before any work ---------------------------------------------------

SPEED = "train.speed_km_h"
BAD_RECIPES = [   # (recipe changes, the key the message must name, a phrase of what is allowed)
    ({"crossings": 2.7}, "recipe.crossings", "an integer"),
    ({"crossings": 0}, "recipe.crossings", "an integer"),
    ({"crossings": True}, "recipe.crossings", "an integer"),
    ({"crossings": 10**8}, "recipe.crossings", "200000"),
    ({"seed": 7.9}, "recipe.seed", "an integer"),
    ({"seed": -1}, "recipe.seed", "an integer >= 0"),
    ({"shard_size": 0}, "recipe.shard_size", "an integer >= 1"),
    ({"noise_realisations": 0.5}, "recipe.noise_realisations", "an integer"),
    ({"passes_per_state": 0}, "recipe.passes_per_state", "an integer"),
    ({"trains_per_state": 4}, "recipe.trains_per_state", "passes_per_state = 4"),
    ({"parameters": {SPEED: {"uniform": [150, 90]}}}, "uniform", "low <= high"),
    ({"parameters": {SPEED: {"uniform": [150]}}}, "uniform", "two finite numbers"),
    ({"parameters": {SPEED: {"uniform": "fast"}}}, "uniform", "two finite numbers"),
    ({"parameters": {SPEED: {"uniform": [90, float("nan")]}}}, "uniform", "two finite numbers"),
    ({"parameters": {SPEED: {"loguniform": [0, 10]}}}, "loguniform", "0 < low"),
    ({"parameters": {SPEED: {"integers": [1.5, 3]}}}, "integers", "two finite integers"),
    ({"parameters": {SPEED: {"normal": [100, -1]}}}, "normal", "standard deviation >= 0"),
    ({"parameters": {SPEED: {"normal": [100, 1], "min": 200, "max": 300}}}, "normal", "probability"),
    ({"parameters": {SPEED: {"normal": [100, 1], "min": 200, "max": 100}}}, "min", "<= max"),
    ({"parameters": {SPEED: {"choice": []}}}, "choice", "a non-empty list"),
    ({"parameters": {SPEED: {"choice": [1, 2], "weights": [1]}}}, "weights", "one per choice"),
    ({"parameters": {SPEED: {"choice": [1, 2], "weights": [-1, 2]}}}, "weights", ">= 0"),
    ({"parameters": {SPEED: {"uniform": [1, 2], "choice": [1]}}}, SPEED, "exactly one of"),
    ({"parameters": {SPEED: {"unifrom": [1, 2]}}}, "unifrom", "Did you mean 'uniform'"),
    ({"parameters": {SPEED: {"grid": [100, 120]}}}, "grid", 'sampling = "grid"'),
    ({"parameters": {SPEED: float("inf")}}, SPEED, "a finite value"),
    ({"sampling": "grid", "parameters": {SPEED: {"grid": list(range(1000))},
                                          "bridge.length_m": {"grid": list(range(1000))}}}, "recipe.parameters", "200000"),
    ({"damage": [{"probability": 2, "location_m": 5, "severity": 0.2}]}, "recipe.damage[0].probability", "[0, 1]"),
    ({"damage": [{"probability": "yes"}]}, "recipe.damage[0].probability", "[0, 1]"),
    ({"damage": {"probability": 1}}, "recipe.damage", "a list of tables"),
    ({"hanging_sleepers": [{"probability": -0.1}]}, "recipe.hanging_sleepers[0].probability", "[0, 1]"),
    ({"splits": {}}, "recipe.splits", "non-empty"),
    ({"splits": {"train": 1.5, "test": -0.5}}, "recipe.splits.train", "[0, 1]"),
    ({"splits": {"train": 0.5, "test": 0.4}}, "recipe.splits", "sum to 1"),
    ({"splits": {"train": "most"}}, "recipe.splits.train", "[0, 1]"),
    ({"splits": {"hold_out": "train.sped_km_h", "test": [1, 2]}}, "recipe.splits.hold_out", "Did you mean"),
    ({"splits": {"hold_out": SPEED, "test": [170, 150]}}, "recipe.splits.test", "low <= high"),
    ({"splits": {"hold_out": SPEED}}, "recipe.splits", "at least one split"),
    ({"base": 5}, "recipe.base", "a scenario table"),
    ({"name": 7}, "recipe.name", "a file name"),
]


@pytest.mark.parametrize("changes, key, allowed", BAD_RECIPES, ids=[str(i) for i in range(len(BAD_RECIPES))])
def test_a_bad_recipe_value_is_a_clear_error_before_any_work(changes, key, allowed):
    import re

    from ttbsense.campaign import recipe_from_dict

    data = {"base": BASE, "crossings": 4, "parameters": {SPEED: {"uniform": [90, 150]}}, **changes}
    with pytest.raises(ScenarioError) as err:
        recipe_from_dict(data)
    msg = str(err.value)
    assert key in msg and allowed in msg, msg
    assert re.search(r"got .+; allowed: |unknown", msg), msg


def write(path: Path, text: str | bytes) -> Path:
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return path


@pytest.mark.parametrize("text, phrase", [
    ("name = 'x'\n[train\n", "invalid TOML"),
    (b"name = '\xff\xfe'\n", "not UTF-8"),
    ("a = " + "[" * 5000 + "]" * 5000, "nested too deeply"),
    ("a = " + "[" * 40 + "]" * 40, "nested 33 levels deep"),
])
@pytest.mark.parametrize("command", ["run", "generate", "plot"])
def test_a_broken_file_is_one_line_on_stderr(tmp_path, capsys, text, phrase, command):
    f = write(tmp_path / "bad.toml", text)
    argv = [command, str(f), "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert phrase in err and "bad.toml" in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_solver_divergence_is_a_user_error_in_the_cli(tmp_path, capsys, monkeypatch):
    import ttbsense.simulation as simulation
    from ttbsense.errors import SolverDivergenceError

    def diverges(*a, **k):
        raise SolverDivergenceError("solver: the response diverged at t = 0.1 s; use solver.newmark = 'damped'")

    monkeypatch.setattr(simulation, "simulate", diverges)
    assert main(["run", str(ROOT / "scenarios" / "ttb2d_example.toml"), "--out", ""]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ttbsense: error: solver: the response diverged") and "Traceback" not in err


@pytest.mark.parametrize("raised, phrase, code", [
    (KeyboardInterrupt(), "interrupted — rerun the same command to resume", 130),
    (OSError(30, "Read-only file system", "/ro/data"), "Read-only file system", 1),
    (OSError(28, "No space left on device"), "No space left on device", 1),
    (MemoryError(), "out of memory", 1),
])
def test_interrupts_and_io_errors_are_one_line(tmp_path, capsys, monkeypatch, raised, phrase, code):
    def fails(*a, **k):
        raise raised

    monkeypatch.setattr(campaign, "generate", fails)
    assert main(["generate", str(SMOKE), "--out", str(tmp_path / "o"), "--workers", "1"]) == code
    err = capsys.readouterr().err
    assert phrase in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_killed_worker_is_one_line(tmp_path, capsys, monkeypatch):
    from concurrent.futures.process import BrokenProcessPool

    def dies(*a, **k):
        raise BrokenProcessPool("A process in the process pool was terminated abruptly")

    monkeypatch.setattr(campaign, "generate", dies)
    assert main(["generate", str(SMOKE), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "a worker process died" in err and "rerun the same command to resume" in err


def test_a_read_only_folder_is_one_line(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        assert main(["generate", str(SMOKE), "--out", str(ro / "d"), "--workers", "1", "--no-progress"]) == 1
    finally:
        ro.chmod(0o755)
    assert "Permission denied" in capsys.readouterr().err


NAN, INF = float("nan"), float("inf")
SMALL = {"train": {"preset": "Manchester_x1", "speed_km_h": 120}, "bridge": {"length_m": 10},
         "geometry": {"approach_length_m": 3, "after_length_m": 2}, "solver": {"max_frequency_hz": 100}}


def accel(**fields):
    return {"sensors": {"sensor": [{"id": "a", "kind": "bridge_accelerometer", "x_m": 5.0, **fields}]}}


BAD_SCENARIOS = [   # (changes to SMALL, the key the message must name): every example of the issue
    *[(accel(**{k: v}), k) for k in ("gain_error", "bias", "clock_offset_s", "noise_density", "drift_per_sqrt_s")
      for v in (NAN, INF)],
    (accel(x_m=NAN), "x_m"),
    ({"sensors": {"sensor": [{"id": "b", "kind": "body_accelerometer", "position_m": NAN}]}}, "position_m"),
    ({"sensors": {"sensor": [{"id": "s", "kind": "strain_gauge", "x_m": 5.0, "y_m": INF}]}}, "y_m"),
    ({"track": {"defects": [{"type": "step", "x_from_bridge_m": 5.0, "height_m": NAN}]}}, "height_m"),
    ({"track": {"defects": [{"type": "dipped_joint", "x_from_bridge_m": NAN, "angle_rad": 0.01}]}}, "x_from_bridge_m"),
    ({"bridge": {"length_m": 10, "damage": [{"type": "crack", "x_m": 5, "depth_ratio": 0.2,
                                             "section_depth_m": -3}]}}, "section_depth_m"),
    ({"solver": {"max_frequency_hz": 0.01}}, "max_frequency_hz"),
    ({"solver": {"max_frequency_hz": INF}}, "max_frequency_hz"),
    ({"solver": {"max_frequency_hz": 100, "dt_s": 1e-9}}, "dt_s"),
    ({"solver": {"ttb2d_compat": "no"}}, "ttb2d_compat"),
    ({"solver": {"interaction": "no"}}, "interaction"),
    ({"geometry": {"reduced_track": "no"}}, "reduced_track"),
    ({"train": {"preset": "Manchester_x1", "speed_km_h": True}}, "speed_km_h"),
    ({"train": {"preset": "Manchester_x1", "speed_km_h": "fast"}}, "speed_km_h"),
    ({"output": {"sleepers_from_bridge": [1.7]}}, "sleepers_from_bridge"),
    ({"output": {"sleepers_from_bridge": [500]}}, "sleepers_from_bridge"),
    ({"output": {"sections_m": 5.0}}, "sections_m"),
    ({"irregularity": {"psd": "FRA5", "seed": 7.9}}, "seed"),
    ({"sensors": {"layouts": [5]}}, "layouts"),
    ({"geometry": {"approach_length_m": 3, "after_length_m": 5000}}, "after_length_m"),
    ({"sensors": {"sensor": [{"id": "r", "kind": "rail_accelerometer", "x_m": -500.0}]}}, "x_m"),
    ({"sensors": {"sensor": [{"id": "s", "kind": "sleeper_accelerometer", "sleeper_from_bridge": 500}]}},
     "sleeper_from_bridge"),
    ({"track": {"defects": [{"type": "wheel_flat", "vehicle": 5, "length_m": 0.05}]}}, "vehicle"),
    (accel(rate_hz=10, highpass_hz=50), "highpass_hz"),
    (accel(rate_hz=1e9), "rate_hz"),
    (accel(bandwidth_hz=20, highpass_hz=30), "highpass_hz"),
    (accel(rate_hz=1e-300), "rate_hz"),
    ({"track": {"overrides": {"sleeper_spacing_m": 1e-6}}}, "sleeper_spacing_m"),
    ({"geometry": {"approach_length_m": 3, "after_length_m": 2, "rail_elements_per_sleeper": 10**7}},
     "rail_elements_per_sleeper"),
    # found by the long fuzz (24 GB before the OOM killer): sizes that are not the layout's
    ({"track": {"hanging_sleepers": [{"from_bridge": 2, "count": 10**18, "gap_m": 0.001}]}}, "count"),
    ({"irregularity": {"psd": "FRA5", "seed": 1, "sample_step_m": 1e-300}}, "sample_step_m"),
    ({"bridge": {"length_m": 10, "damage": [{"type": "crack", "x_m": 5, "depth_ratio": 0.2, "section_depth_m": 1,
                                             "elements_per_side": 10**18}]}}, "elements_per_side"),
]


@pytest.mark.parametrize("changes, key", BAD_SCENARIOS, ids=[str(i) for i in range(len(BAD_SCENARIOS))])
def test_a_bad_scenario_value_is_a_clear_error_before_any_work(changes, key, monkeypatch):
    from ttbsense import simulation
    from ttbsense.scenario import Scenario

    monkeypatch.setattr(simulation, "build", lambda *a, **k: pytest.fail("the model was built"))
    with pytest.raises(ScenarioError) as err:
        simulation.simulate(Scenario.from_dict({**SMALL, **changes}))
    assert key in str(err.value) and "allowed" in str(err.value), str(err.value)


def test_a_bad_position_in_a_recipe_fails_before_any_solve(tmp_path):
    from ttbsense.campaign import recipe_from_dict

    r = recipe_from_dict({"base": {**SMALL, "track": {"defects": [{"type": "wheel_flat", "vehicle": 5,
                                                                     "length_m": 0.05}]}}, "crossings": 6})
    with pytest.raises(ScenarioError, match=r"crossing 0: track.defects\[0\].vehicle: got 5"):
        generate(r, tmp_path, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_100000_sensors_cost_linear_time():
    import time

    from ttbsense.scenario import Scenario

    sensors = [{"id": f"s{i}", "kind": "bridge_accelerometer", "x_m": 5.0} for i in range(100_000)]
    start = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"duplicate ids \['s7'\]"):
        Scenario.from_dict({**SMALL, "sensors": {"sensor": sensors + [sensors[7]]}})
    assert time.perf_counter() - start < 60                # quadratic: hours


def test_a_huge_profile_file_is_refused_by_its_size(tmp_path, monkeypatch):
    import ttbsense.irregularity as irregularity
    from ttbsense.scenario import Scenario
    from ttbsense.simulation import simulate

    f = tmp_path / "p.csv"
    with f.open("w") as out:
        out.write("x_m,r_m\n")
        out.write("0.0,0.0\n" * 200_000)
    monkeypatch.setattr(irregularity, "MAX_PROFILE_BYTES", 2**20)   # 1 MiB here; 128 MiB shipped
    with pytest.raises(ScenarioError, match=r"profile file .*: got '2 MiB'; allowed: at most 1 MiB"):
        simulate(Scenario.from_dict({**SMALL, "irregularity": {"file": str(f)}}))


def test_a_recipe_of_1e8_crossings_is_refused_before_planning(monkeypatch):
    from ttbsense.campaign import recipe_from_dict

    monkeypatch.setattr(campaign, "plan", lambda r: pytest.fail("planned"))
    with pytest.raises(ScenarioError, match=r"recipe.crossings: got 100000000; allowed: an integer 1 … 200000"):
        recipe_from_dict({"base": SMALL, "crossings": 100_000_000})
