"""Worked example (b): a damaged bridge against the healthy one.

The same train, rail profile and temperature cross the 50 m bridge three times: healthy
(``scenarios/damage_healthy_reference.toml``), with a 20 % EI loss over 2 m at quarter span
(``damage_ei_loss_quarter_span.toml``) and with an open crack at midspan
(``damage_crack_midspan.toml``). Prints the first bridge frequency, the quasi-static and dynamic
deflection at the sections and the damage labels, and draws the quarter-span histories.

    python scenarios/examples/damaged_bridge.py out/example_b [--fast]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))   # _common.py, also when loaded by path
from _common import cli, merged, pyplot, save_figure  # noqa: E402

SCENARIOS = Path(__file__).resolve().parents[1]
CASES = ("damage_healthy_reference", "damage_ei_loss_quarter_span", "damage_crack_midspan")
FAST = {"geometry": {"approach_length_m": 6.0, "after_length_m": 3.0},
        "solver": {"max_frequency_hz": 200.0}}


def run(out: Path, fast: bool = False) -> dict:
    plt = pyplot()
    from ttbsense import Scenario, load_scenario, simulate

    results = {}
    for name in CASES:
        scenario = load_scenario(SCENARIOS / f"{name}.toml")
        if fast:
            scenario = Scenario.from_dict(merged(scenario.source, FAST))
        results[name] = simulate(scenario)
    healthy = results[CASES[0]]
    f0 = healthy.bridge.frequencies_hz[0]
    print(f"{'case':30s} {'f1 [Hz]':>9s} {'Δf1':>7s} {'static U(L/4) [mm]':>19s} {'U(L/4) [mm]':>12s}  label")
    rows = {}
    for name, r in results.items():
        sec = r.sections[0]                           # the quarter-span section, 12.5 m
        lab = r.labels()
        rows[name] = {"f1_hz": float(r.bridge.frequencies_hz[0]),
                      "static_disp_min_m": float(sec.static_disp_m.min()),
                      "disp_min_m": float(sec.disp_m.min()), "labels": lab}
        print(f"{name:30s} {rows[name]['f1_hz']:9.4f} {100 * (rows[name]['f1_hz'] / f0 - 1):6.2f}% "
              f"{rows[name]['static_disp_min_m'] * 1e3:19.5f} {rows[name]['disp_min_m'] * 1e3:12.5f}  "
              + (f"{lab['damage_type']} (severity {lab['damage_severity']:.2g} at "
                 f"{lab['damage_location_m']:.4g} m)" if lab["damaged"] else "healthy"))
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    for name, r in results.items():
        ax.plot(r.t_s, r.sections[0].disp_m * 1e3, label=name.replace("damage_", ""))
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"displacement at x = {healthy.sections[0].x_m:g} m [mm]")
    ax.legend()
    figure = save_figure(fig, out / "damaged_vs_healthy.png", fast)
    return {"results": results, "rows": rows, "figure": figure}


if __name__ == "__main__":
    sys.exit(cli(run, __doc__))
