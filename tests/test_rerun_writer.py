"""Rerun recordings: what is written is read back and compared with the result (strict mode on)."""

from __future__ import annotations

import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from ttbsense.scenario import Scenario, load_scenario  # noqa: E402
from ttbsense.simulation import simulate  # noqa: E402
from ttbsense.writers import rerun as rrd  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def strict():
    before = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(before)


@pytest.fixture(scope="module")
def result():
    """A short crossing: 12 m bridge with a crack and a weak zone, two hanging sleepers, sensors."""
    return simulate(Scenario.from_dict({
        "name": "rrd_small",
        "train": {"preset": "Manchester_x1", "speed_km_h": 100},
        "track": {"preset": "Zhai2004",
                  "hanging_sleepers": [{"from_bridge": 3, "count": 2, "gap_m": 0.001}]},
        "bridge": {"length_m": 12, "damage": [
            {"type": "crack", "x_m": 6.0, "depth_ratio": 0.3, "section_depth_m": 0.8},
            {"type": "stiffness_loss", "x_start_m": 2.0, "x_end_m": 3.0, "factor": 0.8}]},
        "geometry": {"approach_length_m": 6, "after_length_m": 3},
        "sensors": {"layouts": ["drive_by", "bridge_shm"], "seed": 1,
                    "sensor": [{"id": "flaky_acc", "kind": "bridge_accelerometer", "x_m": 4.0,
                                "dropout_probability": 0.1}]},
    }))


@pytest.fixture(scope="module")
def recording(result, tmp_path_factory):
    before = rr.strict_mode()
    rr.set_strict_mode(True)
    try:
        path = rrd.write_recording(result, tmp_path_factory.mktemp("rrd") / "crossing_00007.rrd",
                                   recording_id="crossing-00007")
    finally:
        rr.set_strict_mode(before)
    return path


def chunks(path):
    """entity path -> list of record batches (chunk level: every row, nothing merged)."""
    out: dict[str, list] = {}
    for c in RrdReader(path).stream():
        out.setdefault(c.entity_path, []).append(c.to_record_batch())
    return out


def column(batches, name):
    """(time ns int64, values as Python lists) of one component over a temporal entity's chunks."""
    t, v = [], []
    for b in batches:
        if name in b.schema.names and "time" in b.schema.names:
            t.append(b.column("time").cast("int64").to_numpy())
            v += b.column(name).to_pylist()
    order = np.argsort(np.concatenate(t), kind="stable")
    return np.concatenate(t)[order], [v[i] for i in order]


def static_value(batches, name):
    for b in batches:
        if name in b.schema.names and "time" not in b.schema.names:
            return b.column(name).to_pylist()[-1]
    raise KeyError(name)


def test_sensor_channels_equal_the_observations(result, recording):
    data = chunks(recording)
    assert any(np.isnan(o.noisy).any() for o in result.observations)     # dropouts are kept
    for obs in result.observations:
        path = rrd.sensor_entity(obs.spec)
        assert path == f"/sensors/{obs.spec.family}/{obs.spec.id}"
        t_ns, values = column(data[path], "Scalars:scalars")
        np.testing.assert_array_equal(t_ns, np.round(obs.t_s * 1e9).astype(np.int64))
        values = np.array(values)                                        # (n, 2) float64
        np.testing.assert_array_equal(values[:, 0], obs.noisy)           # NaN dropouts as NaN
        np.testing.assert_array_equal(values[:, 1], obs.clean)
        assert static_value(data[path], "SeriesLines:names") == [obs.spec.id] * 2


def test_contact_forces_equal_the_model(result, recording):
    data = chunks(recording)
    for k, veh in enumerate(result.vehicles):
        t_ns, values = column(data[f"/vehicles/{k}/contact_force"], "Scalars:scalars")
        np.testing.assert_array_equal(t_ns, np.round(result.t_s * 1e9).astype(np.int64))
        np.testing.assert_array_equal(np.array(values), veh.contact_force_N)


def test_properties_blueprint_and_store(result, recording):
    reader = RrdReader(recording)
    recs = reader.recordings()
    assert [(s.application_id, s.recording_id) for s in recs] == [("ttbsense", "crossing-00007")]
    assert len(reader.blueprints()) == 1
    data = chunks(recording)
    [labels] = [b.to_pylist()[0] for b in data["/__properties/labels"]]
    expected = result.labels()
    assert set(labels) - {"rerun.controls.RowId"} == set(expected)
    for key, value in expected.items():
        got = labels[key]
        if isinstance(value, list):
            assert got == pytest.approx(value)
        elif isinstance(value, float) and np.isnan(value):
            assert np.isnan(got[0])
        else:
            assert got == [value], key
    assert labels["damaged"] == [True] and labels["hanging_sleeper_count"] == [2]
    [info] = [b.to_pylist()[0] for b in data["/__properties/ttbsense"]]
    assert info["rerun_sdk"][0].startswith(rrd.RERUN_SDK + ".")
    assert info["exaggeration"] == [rrd.default_exaggeration(result)]
    [name] = [b.to_pylist()[0] for b in data["/__properties"]
              if "RecordingInfo:name" in b.schema.names]
    assert name["RecordingInfo:name"] == ["rrd_small"]
    reader.store()                                       # the footer is there (random access)


def test_model_geometry(result, recording):
    data = chunks(recording)
    for path in ("/model/rail", "/model/bridge/deformed", "/model/bridge/undeformed",
                 "/model/supports", "/model/damage/0_crack", "/model/damage/1_stiffness_loss",
                 "/model/hanging_sleepers", "/model/sleepers", "/model/vehicles/0/body",
                 "/model/vehicles/0/bogies", "/model/vehicles/0/wheels", "/scenario"):
        assert path in data, path
    exag = rrd.default_exaggeration(result)
    assert f"{exag:.0e}"[0] in "125" and exag >= 1                  # 1, 2 or 5 × 10ⁿ
    drawn = exag * np.abs(result.bridge.disp_m).max() / result.infrastructure.layout.bridge_length_m
    assert 0.04 / 2.5 <= drawn <= 0.04
    # 25 frames/s of crossing time, on solver steps, and the last step
    t_ns, strips = column(data["/model/bridge/deformed"], "LineStrips2D:strips")
    assert t_ns[0] == 0 and t_ns[-1] == round(result.t_s[-1] * 1e9)
    np.testing.assert_allclose(np.diff(t_ns)[:-1], 40e6, atol=0.51 * result.dt_s * 1e9)
    # the top flange of the deformed girder: −(exaggeration · w − deck offset) at the bridge nodes
    n = len(result.bridge.x_m)
    frame = int(np.argmin(np.abs(t_ns / 1e9 - 0.5 * result.t_s[-1])))
    i = int(np.argmin(np.abs(result.t_s * 1e9 - t_ns[frame])))
    top = np.array(strips[frame][0])[:n]
    np.testing.assert_allclose(top[:, 0], result.infrastructure.layout.bridge_start_m + result.bridge.x_m,
                               rtol=1e-6)
    np.testing.assert_allclose(top[:, 1], -(exag * result.bridge.disp_m[:, i] - rrd.DECK_BELOW_RAIL_M),
                               atol=1e-5)
    # the wheels ride along their track positions
    t_w, wheels = column(data["/model/vehicles/0/wheels"], "Points2D:positions")
    assert len(t_w) == len(t_ns) and len(wheels[0]) == 4
    j = np.round(np.asarray(t_w) / 1e9 / result.dt_s).astype(int)
    np.testing.assert_allclose(np.array(wheels)[:, :, 0], result.vehicles[0].wheel_x_m[j], rtol=1e-6)
    # labels drawn in the model view
    assert any("crack" in s for s in static_value(data["/model/damage/0_crack"], "Points2D:labels"))
    assert static_value(data["/model/hanging_sleepers/labels"], "Points2D:labels") == [
        "hanging sleepers +3…+4 (gap 1 mm)"]
    doc = static_value(data["/scenario"], "TextDocument:text")
    assert doc[0].startswith("# rrd_small") and f"× **{exag:g}**" in doc[0]


@pytest.mark.skipif(shutil.which("rerun") is None, reason="the rerun CLI is not installed")
def test_rrd_verify_passes(recording, tmp_path):
    sprung = simulate(load_scenario(ROOT / "scenarios" / "sprung_mass_vbi.toml"))   # no track, no sensors
    other = rrd.write_recording(sprung, tmp_path / "sprung.rrd", frame_rate_hz=10, exaggeration=500)
    run = subprocess.run(["rerun", "rrd", "verify", str(recording), str(other)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "2 files verified without error" in run.stderr


def test_crash_while_writing_leaves_no_file(result, tmp_path, monkeypatch):
    calls = {"n": 0}
    original = rr.RecordingStream.send_columns

    def failing(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 5:
            raise RuntimeError("disk full")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(rr.RecordingStream, "send_columns", failing)
    target = tmp_path / "crossing.rrd"
    with pytest.raises(RuntimeError, match="disk full"):
        rrd.write_recording(result, target)
    assert list(tmp_path.iterdir()) == []                # nothing named as finished, no leftovers

    target.write_bytes(b"previous good file")
    calls["n"] = 0
    with pytest.raises(RuntimeError, match="disk full"):
        rrd.write_recording(result, target)
    assert target.read_bytes() == b"previous good file"
    assert list(tmp_path.iterdir()) == [target]


def test_rerun_warning_is_an_error_even_without_strict_mode(result, tmp_path, monkeypatch):
    from rerun.error_utils import RerunWarning

    rr.set_strict_mode(False)

    def warn(*args, **kwargs):
        warnings.warn("dropped", RerunWarning)

    monkeypatch.setattr(rrd, "_log_model", warn)
    with pytest.raises(RerunWarning):
        rrd.write_recording(result, tmp_path / "x.rrd")
    assert list(tmp_path.iterdir()) == []


def test_sensor_entities_match_the_parquet_sensor_table(result):
    parquet = pytest.importorskip("ttbsense.writers.parquet")
    for obs in result.observations:
        assert rrd.sensor_entity(obs.spec) == parquet.entity_path(obs.spec)


def test_arguments_are_checked(result, tmp_path):
    with pytest.raises(ValueError, match="frame_rate_hz"):
        rrd.write_recording(result, tmp_path / "x.rrd", frame_rate_hz=0)
    with pytest.raises(ValueError, match="exaggeration"):
        rrd.write_recording(result, tmp_path / "x.rrd", exaggeration=float("nan"))
    assert list(tmp_path.iterdir()) == []
