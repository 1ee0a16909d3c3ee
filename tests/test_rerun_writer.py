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
ESCAPED_ID = "acc 2/top (ü)"          # an id whose entity path part needs escaping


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
                                "dropout_probability": 0.1},
                               {"id": ESCAPED_ID, "kind": "bridge_accelerometer", "x_m": 8.0}]},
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
        assert path == f"/sensors/{obs.spec.family}/{rr.escape_entity_path_part(obs.spec.id)}"
        t_ns, values = column(data[path], "Scalars:scalars")
        np.testing.assert_array_equal(t_ns, np.round(obs.t_s * 1e9).astype(np.int64))
        si = static_value(data[path], "si_per_display_unit")[0]          # display unit → SI
        values = np.array(values) * si                                   # (n, 2) float64
        np.testing.assert_allclose(values[:, 0], obs.noisy, rtol=1e-12)  # NaN dropouts as NaN
        np.testing.assert_allclose(values[:, 1], obs.clean, rtol=1e-12)
        assert static_value(data[path], "SeriesLines:names") == [f"{obs.spec.id} noisy",
                                                                 f"{obs.spec.id} clean"]


def test_views_show_readable_units(result, recording):
    """Each view in the largest unit where its largest value reads ≥ 0.1 (mm, mm/s², µε, mrad,
    kN): between 0.1 and 100 unless no larger or smaller unit exists."""
    data = chunks(recording)
    views: dict[str, list] = {}
    for o in result.observations:
        path = rrd.sensor_entity(o.spec)
        unit = static_value(data[path], "display_unit")[0]
        shown = np.array(column(data[path], "Scalars:scalars")[1])
        views.setdefault(rrd._view_key(o.spec), []).append((o.spec.unit, unit, np.nanmax(np.abs(shown))))
    for key, members in views.items():
        [(si, unit)] = {(a, b) for a, b, _ in members}                # one unit per view
        choices = [name for name, _ in rrd.DISPLAY_UNITS[si]]
        peak = max(p for _, _, p in members)
        assert peak >= 0.1 or unit == choices[-1], key
        assert peak < 100 or unit == choices[0], key
    assert views["strain"][0][1] == "µε" and views["accel_wheel"][0][1] == "m/s²"
    assert views["accel_bridge"][0][1] == "mm/s²" and views["position"][0][1] == "m"
    assert static_value(data["/vehicles/0/contact_force"], "display_unit") == ["kN"]
    assert rrd.display_unit("m", 6.4e-4) == ("mm", 1e-3) and rrd.display_unit("m", 0.052) == ("mm", 1e-3)
    assert rrd.display_unit("m/s^2", 0.02) == ("mm/s²", 1e-3) and rrd.display_unit("m", 6e-5) == ("µm", 1e-6)
    assert rrd.display_unit("N·m", 3.7e6) == ("kN·m", 1e3)
    assert rrd.display_unit("furlong", 3.0) == ("furlong", 1.0)


def test_section_channels_equal_the_model(result, recording):
    """The model's displacement, acceleration and moment at the output sections (midspan when
    none are given) are in the recording, in their views' units."""
    data = chunks(recording)
    [mid] = result.output_sections()
    assert result.sections == () and mid.x_m == pytest.approx(6.0, abs=0.31)
    for path, field in (("/sections/displacement", "disp_m"), ("/sections/acceleration", "accel_m_s2"),
                        ("/sections/bending_moment", "bending_moment_Nm")):
        t_ns, values = column(data[path], "Scalars:scalars")
        np.testing.assert_array_equal(t_ns, np.round(result.t_s * 1e9).astype(np.int64))
        si = static_value(data[path], "si_per_display_unit")[0]
        np.testing.assert_allclose(np.array(values)[:, 0] * si, getattr(mid, field), rtol=1e-12)
        assert static_value(data[path], "SeriesLines:names") == [f"model x = {mid.x_m:g} m"]


def test_contact_forces_equal_the_model(result, recording):
    data = chunks(recording)
    for k, veh in enumerate(result.vehicles):
        t_ns, values = column(data[f"/vehicles/{k}/contact_force"], "Scalars:scalars")
        np.testing.assert_array_equal(t_ns, np.round(result.t_s * 1e9).astype(np.int64))
        assert static_value(data[f"/vehicles/{k}/contact_force"], "display_unit") == ["kN"]
        np.testing.assert_allclose(np.array(values) * 1e3, veh.contact_force_N, rtol=1e-12)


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


def test_the_dataset_names_the_entity_paths_of_the_recording_even_for_escaped_ids(result, recording):
    from ttbsense.writers.entities import escape_part
    from ttbsense.writers.parquet import sensors_table

    for part in (ESCAPED_ID, "a\tb\nc", "x:y=1", "naïve-é.1_2", "😀", "\u0c15\u0c43", "back\\slash"):
        assert escape_part(part) == rr.escape_entity_path_part(part)
    specs = [o.spec for o in result.observations]
    table = sensors_table(specs, {o.spec.id: len(o.t_s) for o in result.observations}).to_pylist()
    paths = {row["sensor_id"]: row["rerun_entity_path"] for row in table}
    assert paths[ESCAPED_ID] != f"/sensors/accel/{ESCAPED_ID}"          # it was escaped
    recorded = set(chunks(recording))
    for spec in specs:
        assert paths[spec.id] == rrd.sensor_entity(spec) and paths[spec.id] in recorded


def test_arguments_are_checked(result, tmp_path):
    with pytest.raises(ValueError, match="frame_rate_hz"):
        rrd.write_recording(result, tmp_path / "x.rrd", frame_rate_hz=0)
    with pytest.raises(ValueError, match="exaggeration"):
        rrd.write_recording(result, tmp_path / "x.rrd", exaggeration=float("nan"))
    assert list(tmp_path.iterdir()) == []


def test_labels_do_not_overlap_on_a_short_bridge(result, recording):
    """Support, damage and sensor labels of the 12 m bridge, as placed in the file: labels of
    one row are apart by their estimated width on screen, rows a line of text apart."""
    data = chunks(recording)
    labels = []
    for path in ("/model/supports", "/model/damage/0_crack", "/model/damage/1_stiffness_loss",
                 "/model/sensors/labels", "/model/hanging_sleepers/labels"):
        pos = static_value(data[path], "Points2D:positions")
        labels += list(zip(pos, static_value(data[path], "Points2D:labels")))
    assert len(labels) >= 2 + 2 + 5 + 1
    frames = rrd._Frames(result, 25.0, rrd.default_exaggeration(result))
    lay = rrd._Layout(result, frames)
    m_per_px = max((lay.x_range[1] - lay.x_range[0]) / rrd.MODEL_VIEW_PX[0],
                   (lay.y_range[1] - lay.y_range[0]) / rrd.MODEL_VIEW_PX[1])
    line = rrd.LABEL_PX[1] * m_per_px
    assert all(lay.y_range[0] < y < lay.y_range[1] - 0.5 * line for (_, y), _ in labels)
    for i, ((xa, ya), a) in enumerate(labels):
        for (xb, yb), b in labels[i + 1:]:
            if abs(ya - yb) < 1e-5:
                gap = abs(xa - xb) - 0.5 * (len(a) + len(b)) * rrd.LABEL_PX[0] * m_per_px
                assert gap >= -1e-5, (a, b)            # float32 positions
            else:
                assert abs(ya - yb) >= line - 1e-5, (a, b)
    assert len({round(y, 6) for (_, y), _ in labels}) >= 2      # it did need a second row
    assert rrd.label_rows([(0.0, "abcd"), (1.0, "ab"), (6.0, "abcd"), (0.5, "a"), (-3.6, "a")],
                          1.0) == [0, 1, 0, 2, 0]


def test_sensor_markers_follow_the_deformed_girder(result, recording):
    data = chunks(recording)
    t_ns, pos = column(data["/model/sensors"], "Points2D:positions")
    exag = rrd.default_exaggeration(result)
    x0 = result.infrastructure.layout.bridge_start_m
    xb = x0 + result.bridge.x_m
    depth = rrd._section_depth(result)
    pos = np.array(pos)                                        # (frames, markers, 2)
    on_bridge = (pos[0, :, 0] >= xb[0]) & (pos[0, :, 0] <= xb[-1])
    assert on_bridge.sum() >= 4
    moved = 0
    for f in range(len(t_ns)):
        i = int(round(t_ns[f] / 1e9 / result.dt_s))
        w = np.interp(pos[f, on_bridge, 0], xb, result.bridge.disp_m[:, i])
        np.testing.assert_allclose(pos[f, on_bridge, 1], rrd.DECK_BELOW_RAIL_M + 0.65 * depth - exag * w,
                                   atol=1e-5)
        moved = max(moved, float(np.abs(exag * w).max()))
    assert moved > 0.1                                         # drawn deflection visible (m)
