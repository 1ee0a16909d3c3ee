"""Worked example (c): hanging sleepers seen by axle-box accelerometers and by the track.

Three consecutive sleepers just before the bridge hang over a 2 mm gap
(``scenarios/hanging_sleepers_before_bridge.toml``). The crossing is run with and without them,
with ADXL372 axle-box accelerometers on the first and last wheel of the vehicle and the
track-side sensors of the ``track`` layout. Prints the peak support force of each sleeper near
the defect (the neighbours carry more, the hanging ones less) and the axle-box response over the
defect, and draws the axle-box signals and the sleeper forces.

    python scenarios/examples/hanging_sleepers_axle_box.py out/example_c [--fast]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))   # _common.py, also when loaded by path
from _common import cli, merged, pyplot, save_figure  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[1] / "hanging_sleepers_before_bridge.toml"
SENSORS = {"layouts": ["track"], "seed": 5, "sensor": [
    {"id": "axle_box_w0", "preset": "ADXL372_axle_box", "wheel": 0},
    {"id": "axle_box_w3", "preset": "ADXL372_axle_box", "wheel": 3},
]}
WATCHED = list(range(-7, 3))          # sleepers (from the bridge) whose support force is kept
FAST = {"bridge": {"length_m": 12.0},
        "geometry": {"approach_length_m": 15.0, "after_length_m": 3.0},
        "solver": {"max_frequency_hz": 250.0}, "output": {"sections_m": [6.0]}}


def run(out: Path, fast: bool = False) -> dict:
    plt = pyplot()
    from ttbsense import Scenario, load_scenario, simulate
    from ttbsense.plots import sensor_signals

    source = merged(load_scenario(SCENARIO).source,
                    {"sensors": SENSORS, "output": {"sleepers_from_bridge": WATCHED}})
    if fast:
        source = merged(source, FAST)
    hanging = simulate(Scenario.from_dict(source))
    healthy_source = merged(source, {"track": {"hanging_sleepers": []}, "name": "no_hanging_sleepers"})
    healthy = simulate(Scenario.from_dict(healthy_source))

    def peaks(result):
        return {s.from_bridge: float(s.force_N.max()) for s in result.sleepers}

    p_hang, p_ok = peaks(hanging), peaks(healthy)
    flags = {s.from_bridge: s for s in hanging.sleepers}
    print("sleeper  hanging  peak support force [kN]: healthy → with hanging sleepers")
    for k in sorted(set(p_hang) & set(p_ok)):
        s = flags[k]
        contact = s.contact_times_s(hanging.t_s)
        state = ("closes " + f"{contact[0]:.3f}–{contact[1]:.3f} s" if contact else "never closes") \
            if s.hanging else ""
        print(f"{k:7d}  {'yes' if s.hanging else '   ':7s}  {p_ok[k] / 1e3:7.2f} → {p_hang[k] / 1e3:7.2f}  {state}")
    x_def = float(np.mean([s.x_m for s in hanging.sleepers if s.hanging]))
    obs = {o.id: o for o in hanging.observations}
    ref = {o.id: o for o in healthy.observations}
    front = hanging.vehicles[0].wheel_x_m[:, 0]
    rows = {}
    for sid in ("axle_box_w0", "axle_box_w3"):
        o = obs[sid]
        wheel = 0 if sid.endswith("w0") else 3
        x = np.interp(o.t_s, hanging.t_s, hanging.vehicles[0].wheel_x_m[:, wheel])
        near = np.abs(x - x_def) < 2.0                 # the wheel within 2 m of the defect
        diff = np.abs(o.clean[near] - ref[sid].clean[near])
        rows[sid] = {"peak_abs_m_s2": float(np.nanmax(np.abs(o.noisy[near]))),
                     "peak_change_m_s2": float(diff.max())}
        print(f"{sid}: |a| max over the defect {rows[sid]['peak_abs_m_s2']:.3g} m/s², change from "
              f"healthy up to {rows[sid]['peak_change_m_s2']:.3g} m/s² (clean signals), "
              f"{o.spec.rate_hz:g} Hz, noise step {o.spec.quantisation_step:.3g} m/s²")
    out.mkdir(parents=True, exist_ok=True)
    a, h = obs["axle_box_w0"], ref["axle_box_w0"]
    fig = sensor_signals(a.t_s, np.column_stack([a.clean, h.clean]), np.column_stack([a.noisy, h.noisy]),
                         names=["axle box w0, hanging sleepers", "axle box w0, healthy"],
                         unit="m/s²", title="Front axle box over three hanging sleepers")
    figures = [save_figure(fig, out / "axle_box_w0.png", fast)]
    fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    for s in hanging.sleepers:
        ax.plot(hanging.t_s, s.force_N / 1e3, lw=1.5 if s.hanging else 0.8,
                label=f"sleeper {s.from_bridge:+d}" + (" (hanging)" if s.hanging else ""))
    ax.axvspan(*np.interp([x_def - 1, x_def + 1], front, hanging.t_s), color="0.9")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("support force [kN], compression +")
    ax.legend(ncol=3, fontsize=7)
    figures.append(save_figure(fig, out / "sleeper_forces.png", fast))
    return {"hanging": hanging, "healthy": healthy, "peaks": (p_ok, p_hang), "axle_box": rows,
            "figures": figures}


if __name__ == "__main__":
    sys.exit(cli(run, __doc__))
