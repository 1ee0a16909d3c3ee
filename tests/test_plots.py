"""Every figure is drawn from one short crossing, labelled with units and not blank; the maps show
the result's own extremes; the CLI and the API write PNGs; bad names suggest the right one."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure

from ttbsense import plots
from ttbsense.cli import main
from ttbsense.errors import ScenarioError
from ttbsense.scenario import Scenario
from ttbsense.simulation import simulate

# A 12 m bridge with a stiffness loss and two hanging sleepers: ~640 steps, ~0.1 s to run.
SHORT_TOML = """
name = "short_plots"
[train]
preset = "Manchester_x1"
speed_km_h = 120
[track]
preset = "Zhai2004"
[[track.hanging_sleepers]]
from_bridge = 5
count = 2
gap_m = 0.001
[bridge]
preset = "Xia2003_50m"
length_m = 12
supports = "simply_supported"
[[bridge.damage]]
type = "stiffness_loss"
x_start_m = 3.0
x_end_m = 4.2
factor = 0.8
[irregularity]
psd = "FRA6"
seed = 3
[geometry]
approach_length_m = 6
after_length_m = 3
[solver]
max_frequency_hz = 250
[output]
sections_m = [6.0, 3.0]
"""

# Units each figure must show in its axis / colour-bar labels.
UNITS = {
    "model_sketch": ["Track coordinate x (m)", "Bridge-local x (m)"],
    "vehicle_response": ["Time t (s)", "(mm)", "(mm/s)", "(m/s²)", "(mrad)", "(mrad/s)", "(rad/s²)"],
    "contact_force_time": ["Time t (s)", "(kN)", "F / F_static"],
    "contact_force_space": ["(m)", "(kN)"],
    "bridge_contours": ["Bridge-local x (m)", "Time t (s)", "(mm)", "(kN·m)", "(kN)", "(m/s²)"],
    "bridge_static_contours": ["Bridge-local x (m)", "Time t (s)", "(mm)", "(kN·m)", "(kN)"],
    "section_histories": ["Time t (s)", "(mm)", "(kN·m)", "(kN)", "(m/s²)"],
    "model_deformation": ["Track coordinate x (m)", "Rail w (mm)", "Sleeper w (mm)", "Bridge / ballast w (mm)"],
    "model_rotation": ["Bridge-local x (m)", "Displacement w (mm)", "(mrad)"],
    "bridge_modes": ["Bridge-local x (m)", "w / w_max (–)"],
    "vehicle_position": ["Time t (s)", "Axle position x (m)", "Speed (km/h)", "Acceleration (m/s²)"],
    "irregularity": ["Track coordinate x (m)", "Time t (s)", "Elevation r (mm)", "(mm)"],
}


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return Scenario.from_dict(tomllib.loads(SHORT_TOML))


@pytest.fixture(scope="module")
def result(scenario):
    return simulate(scenario, record_track=True)


@pytest.fixture(scope="module")
def figures(result) -> dict[str, Figure]:
    return {name: fn(result) for name, fn in plots.FIGURES.items()}


def _render(fig: Figure) -> np.ndarray:
    """Grey levels (0-255) of the drawn canvas."""
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba()).astype(float)
    return rgba[..., :3].mean(axis=2)


def _labels(fig: Figure) -> str:
    """Every axis label of the figure, secondary axes included."""
    out = []
    for ax in fig.axes:
        for a in [ax, *getattr(ax, "child_axes", [])]:
            out += [a.get_xlabel(), a.get_ylabel()]
    return " | ".join(out)


def _data_axes(fig: Figure):
    return [ax for ax in fig.axes if ax.get_ylabel() and (ax.lines or ax.collections)]


def _blank(fig: Figure) -> bool:
    """True if the canvas, or any labelled data panel on it, is a flat colour."""
    grey = _render(fig)
    if grey.var() < 50:
        return True
    h = grey.shape[0]
    for ax in _data_axes(fig):
        x0, y0, x1, y1 = (int(round(v)) for v in ax.get_window_extent().extents)
        panel = grey[h - y1:h - y0, x0:x1]
        if panel.size == 0 or panel.std() < 3:
            return True
    return False


def test_blank_detector_catches_an_empty_figure():
    fig = plots._figure(4, 3)
    assert _blank(fig)
    ax = fig.add_subplot()
    ax.set_ylabel("y (mm)")
    ax.plot([0, 1], [0, 1])
    assert not _blank(fig)


@pytest.mark.parametrize("name", list(plots.FIGURES))
def test_each_figure_is_labelled_and_not_blank(figures, result, name):
    fig = figures[name]
    assert isinstance(fig, Figure)
    labels = _labels(fig)
    for unit in UNITS[name]:
        assert unit in labels, f"{name}: no label with {unit!r} in {labels!r}"
    if name != "model_sketch":
        assert all(ax.get_ylabel() for ax in _data_axes(fig))
    assert result.scenario.name in fig.get_suptitle()
    assert not _blank(fig), f"{name} renders blank"


def _meshes(fig: Figure) -> dict[str, QuadMesh]:
    return {c.get_label(): c for ax in fig.axes for c in ax.collections
            if isinstance(c, QuadMesh) and not c.get_label().startswith("_")}   # not colour bars


def test_contour_extremes_are_the_results(figures, result):
    b = result.bridge
    dyn = _meshes(figures["bridge_contours"])
    expected = {"Displacement": b.disp_m * 1e3, "Bending moment, sagging +": b.bending_moment_Nm / 1e3,
                "Shear force": b.shear_N / 1e3, "Acceleration": b.accel_m_s2}
    assert set(dyn) == set(expected)
    for title, field in expected.items():
        shown = np.asarray(dyn[title].get_array())
        assert shown.size == field.size
        np.testing.assert_allclose([shown.max(), shown.min()], [field.max(), field.min()], rtol=1e-12)
    s = result.summary()["bridge"]
    assert s["disp_min_m"] * 1e3 == pytest.approx(np.asarray(dyn["Displacement"].get_array()).min())
    titles = " ".join(ax.get_title() for ax in figures["bridge_contours"].axes)
    assert f"min {plots._value(s['disp_min_m'] * 1e3)} mm" in titles
    assert f"max {plots._value(s['bending_moment_max_Nm'] / 1e3)} kN·m" in titles

    sta = _meshes(figures["bridge_static_contours"])
    shown = np.asarray(sta["Static displacement"].get_array())
    assert shown.min() == pytest.approx(s["static_disp_min_m"] * 1e3, rel=1e-12)
    # the static map uses the dynamic map's colour scale, so the two compare by eye
    for d, st in (("Displacement", "Static displacement"), ("Shear force", "Static shear force")):
        assert (dyn[d].norm.vmin, dyn[d].norm.vmax) == (sta[st].norm.vmin, sta[st].norm.vmax)


def test_contact_force_figures_show_the_zero_line_and_every_wheel(figures, result):
    n_wheels = result.vehicles[0].contact_force_N.shape[1]
    for name in ("contact_force_time", "contact_force_space"):
        lines = [ln for ax in figures[name].axes for ln in ax.lines]
        zero = [ln for ln in lines if ln.get_label().startswith("F = 0")]
        assert zero and np.all(np.asarray(zero[0].get_ydata()) == 0)
        wheels = {ln.get_label() for ln in lines if ln.get_label().startswith("wheel")}
        assert len(wheels) == n_wheels


def test_model_deformation_needs_the_recorded_track(scenario):
    with pytest.raises(ScenarioError, match="record_track=True"):
        plots.model_deformation(simulate(scenario))


def test_model_deformation_track_matches_the_result(result, figures):
    state = plots.track_response(result)
    np.testing.assert_allclose(state.bridge_w_m, result.bridge.disp_m.T, rtol=0, atol=1e-12)
    lay = result.infrastructure.layout
    assert state.rail_w_m.shape == (result.n_steps, lay.rail_elements + 1)
    assert state.sleeper_w_m.shape[1] == lay.n_sleepers
    k = np.unravel_index(np.argmin(result.bridge.disp_m), result.bridge.disp_m.shape)[1]
    assert f"t = {result.t_s[k]:.3f} s" in figures["model_deformation"].get_suptitle()
    later = plots.model_deformation(result, time_s=float(result.t_s[-1]))
    assert f"t = {result.t_s[-1]:.3f} s" in later.get_suptitle()
    with pytest.raises(ScenarioError, match="plot time"):
        plots.model_deformation(result, time_s=99.0)


def test_sketch_from_the_scenario_marks_damage_and_hanging_sleepers(scenario):
    fig = plots.model_sketch(scenario)          # built, not run
    texts = " ".join(t.get_text() for ax in fig.axes for t in ax.texts)
    assert "EI ×0.8" in texts and "2 sleepers hanging, gap 1 mm" in texts
    assert "section 1 at 6 m" in texts


def test_irregularity_under_each_wheel(figures, result):
    ax = figures["irregularity"].axes[1]
    traces = [ln for ln in ax.lines if ln.get_label().startswith("wheel")]
    assert len(traces) == result.vehicles[0].irregularity_m.shape[1]
    np.testing.assert_allclose(traces[0].get_ydata(), result.vehicles[0].irregularity_m[:, 0] * 1e3)


def test_sensor_signals_from_arrays():
    t = np.linspace(0, 2, 400)
    clean = np.stack([np.sin(2 * np.pi * 3 * t), 1e-3 * np.cos(2 * np.pi * t)], axis=1)
    noisy = clean + np.random.default_rng(0).normal(0, [0.05, 1e-4], clean.shape)
    fig = plots.sensor_signals(t, clean, noisy, names=["Midspan acceleration", "Midspan deflection"],
                               unit=["m/s²", "mm"], scale=[1.0, 1e3])
    assert "(m/s²)" in _labels(fig) and "(mm)" in _labels(fig) and "Time t (s)" in _labels(fig)
    legend = " ".join(t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts())
    assert "SNR" in legend and "clean" in legend
    assert not _blank(fig)
    with pytest.raises(ValueError, match="nt"):
        plots.sensor_signals(t, clean, noisy[:-1])


def test_save_figures_writes_pngs_atomically(result, tmp_path):
    paths = plots.save_figures(result, "model_sketch,irregularity", tmp_path, dpi=60)
    assert [p.name for p in paths] == ["short_plots_model_sketch.png", "short_plots_irregularity.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(q.name for q in tmp_path.iterdir()) == sorted(p.name for p in paths)  # no temp files


def test_sketch_alone_does_not_run_the_scenario(scenario, tmp_path, monkeypatch):
    import ttbsense.simulation

    def no_run(*_):
        raise AssertionError("the sketch must not run the crossing")

    monkeypatch.setattr(ttbsense.simulation, "simulate", no_run)
    (path,) = plots.save_figures(scenario, ["model_sketch"], tmp_path, dpi=50)
    assert path.is_file()


def test_bad_figure_names_suggest_the_closest():
    with pytest.raises(ScenarioError, match="Did you mean 'bridge_contours'"):
        plots.figure_names("bridge_contour")
    with pytest.raises(ScenarioError, match="sensor data"):
        plots.figure_names(["sensor_signals"])
    assert plots.figure_names(None) == list(plots.FIGURES)
    assert plots.figure_names("all") == list(plots.FIGURES)


def test_cli_plot_writes_the_figures(tmp_path, capsys):
    toml = tmp_path / "short.toml"
    toml.write_text(SHORT_TOML)
    out = tmp_path / "figs"
    assert main(["plot", str(toml), "--figures", "model_sketch,section_histories", "--out", str(out),
                 "--dpi", "50"]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(out / "short_plots_model_sketch.png"),
                       str(out / "short_plots_section_histories.png")]
    assert all((out / p).is_file() for p in printed)


def test_cli_plot_reports_a_bad_name(tmp_path, capsys):
    toml = tmp_path / "short.toml"
    toml.write_text(SHORT_TOML)
    assert main(["plot", str(toml), "--figures", "contact_force_tim", "--out", str(tmp_path)]) == 2
    assert "Did you mean 'contact_force_time'" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.png"))


def test_rotation_snapshot_shows_the_results_rotation(figures, result):
    """The drawn rotation is the result's θ at the instant of the largest deflection (mrad)."""
    k = int(np.unravel_index(np.argmin(result.bridge.disp_m), result.bridge.disp_m.shape)[1])
    ax_w, ax_r = _data_axes(figures["model_rotation"])
    [line] = [ln for ln in ax_r.get_lines() if ln.get_label() == "deck rotation"]
    np.testing.assert_allclose(line.get_ydata(), result.bridge.rotation_rad[:, k] * 1e3, rtol=1e-12)
    [disp] = [ln for ln in ax_w.get_lines() if ln.get_label() == "deck displacement"]
    assert disp.get_ydata().min() == pytest.approx(result.bridge.disp_m.min() * 1e3, rel=1e-12)
    texts = " ".join(t.get_text() for t in ax_r.texts)
    assert f"{result.bridge.rotation_rad[:, k].max() * 1e3:.4g}" in texts.replace("\N{MINUS SIGN}", "-")
    fig = plots.model_rotation(result, time_s=0.5)
    assert "t = 0.500 s" in fig.get_suptitle()
    with pytest.raises(ScenarioError, match="plot time"):
        plots.model_rotation(result, time_s=99.0)


def test_bridge_modes_are_the_simply_supported_beams(figures, result, scenario):
    """Frequencies equal the model's bridge frequencies (1e-6); healthy, they are
    f_n = (n²π/2L²)√(EI/μ) within 0.5 % and the shapes sin(nπx/L) (MAC > 0.999)."""
    from ttbsense.model import bridge_modes
    from ttbsense.simulation import build

    f, _ = bridge_modes(result.infrastructure, 4)
    np.testing.assert_allclose(f, result.bridge.frequencies_hz[:4], rtol=1e-6)
    healthy = tomllib.loads(SHORT_TOML)
    del healthy["bridge"]["damage"]
    infra = build(Scenario.from_dict(healthy)).infrastructure
    f, shapes = bridge_modes(infra, 4)
    x = infra.bridge.node_x_m - infra.layout.bridge_start_m
    L = float(x[-1])
    spec = Scenario.from_dict(healthy).bridge
    for n in range(4):
        closed = ((n + 1) ** 2 * np.pi / (2 * L ** 2)) * np.sqrt(spec.EI_Nm2 / spec.mass_kg_m)
        assert f[n] == pytest.approx(closed, rel=5e-3)
        s = np.sin((n + 1) * np.pi * x / L)
        assert (s @ shapes[n]) ** 2 / ((s @ s) * (shapes[n] @ shapes[n])) > 0.999
    f, _ = bridge_modes(result.infrastructure, 4)
    axes = _data_axes(figures["bridge_modes"])
    assert len(axes) == 4
    for n, ax in enumerate(axes):
        [line] = [ln for ln in ax.get_lines() if ln.get_label() == f"mode {n + 1}"]
        assert np.abs(line.get_ydata()).max() == pytest.approx(1.0)
        assert f"{f[n]:.4g} Hz" in ax.get_title(loc="left")
    assert not _blank(plots.bridge_modes(scenario))                 # from the scenario, no run


def test_vehicle_position_shows_every_axle_and_the_speed(figures, result):
    ax_x, ax_v, ax_a = _data_axes(figures["vehicle_position"])
    lines = [ln for ln in ax_x.get_lines()]
    assert len(lines) == sum(v.wheel_x_m.shape[1] for v in result.vehicles)
    assert max(ln.get_ydata().max() for ln in lines) == pytest.approx(result.vehicles[0].wheel_x_m.max())
    [v] = ax_v.get_lines()
    np.testing.assert_allclose(v.get_ydata(), result.scenario.speed_m_s * 3.6, rtol=1e-9)
    [a] = ax_a.get_lines()
    assert np.abs(a.get_ydata()).max() < 1e-6                       # constant speed
