"""Worked example (a): the TTB-2D illustrative example and its figures.

One Manchester benchmark vehicle at 120 km/h over the 50 m bridge of Xia et al. (2003) on the
ballasted track of Zhai et al. (2004) with an FRA class 6 rail profile
(``scenarios/ttb2d_example.toml``). Prints the figures TTB-2D reports, writes them as JSON and
draws TTB-2D's figures as PNG files.

    python scenarios/examples/ttb2d_example.py out/example_a          # full run, every figure
    python scenarios/examples/ttb2d_example.py out/example_a --fast   # short track, coarse steps

``--fast`` (or the environment variable ``TTBSENSE_FAST=1``) shortens the approach and after
lengths, halves the resolved frequency and draws three figures at low resolution: the numbers
then differ slightly from TTB-2D's.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))   # _common.py, also when loaded by path
from _common import cli, figure_dpi, merged, pyplot  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[1] / "ttb2d_example.toml"
FAST = {"geometry": {"approach_length_m": 6.0, "after_length_m": 3.0},
        "solver": {"max_frequency_hz": 200.0}}
FAST_FIGURES = ["model_sketch", "section_histories", "contact_force_time"]


def run(out: Path, fast: bool = False) -> dict:
    pyplot()                                  # the Agg backend for save_figures
    from ttbsense import Scenario, load_scenario, simulate
    from ttbsense.plots import save_figures

    scenario = load_scenario(SCENARIO)
    if fast:
        scenario = Scenario.from_dict(merged(scenario.source, FAST))
    result = simulate(scenario, record_track=not fast)   # the whole track: model_deformation
    s = result.summary()
    b, sec, veh = s["bridge"], s["sections"][0], s["vehicles"][0]
    print(f"{scenario.name}: {result.n_steps} steps of {result.dt_s * 1e3:.3f} ms, {result.n_dofs} DOFs")
    print(f"  Sol.Beam.U.min   = {b['disp_min_m'] * 1e3:8.4f} mm at x = {b['disp_min_x_m']:.2f} m")
    print(f"  Sol.Beam.BM.max  = {b['bending_moment_max_Nm'] / 1e3:8.1f} kN·m at x = {b['bending_moment_max_x_m']:.2f} m")
    print(f"  Sol.Beam.Acc.max = {b['accel_abs_max_m_s2']:8.4f} m/s² at x = {b['accel_abs_max_x_m']:.2f} m")
    print(f"  section {sec['x_m']:g} m: U min {sec['disp_min_m'] * 1e3:.4f} mm (static "
          f"{sec['static_disp_min_m'] * 1e3:.4f} mm), BM max {sec['bending_moment_max_Nm'] / 1e3:.1f} kN·m")
    print(f"  contact force {veh['contact_force_min_N'] / 1e3:.2f} … {veh['contact_force_max_N'] / 1e3:.2f} kN "
          "(compression positive; TTB-2D prints these negative)")
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
    figures = save_figures(result, FAST_FIGURES if fast else "all", out, dpi=figure_dpi(fast))
    for p in figures:
        print(f"  wrote {p}")
    return {"result": result, "summary": s, "figures": figures}


if __name__ == "__main__":
    sys.exit(cli(run, __doc__))
