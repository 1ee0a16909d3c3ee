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

import argparse
import json
import os
import sys
from pathlib import Path

SCENARIO = Path(__file__).resolve().parents[1] / "ttb2d_example.toml"
FAST = {"geometry": {"approach_length_m": 6.0, "after_length_m": 3.0},
        "solver": {"max_frequency_hz": 200.0}}
FAST_FIGURES = ["model_sketch", "section_histories", "contact_force_time"]


def merged(base: dict, changes: dict) -> dict:
    """``base`` with the tables of ``changes`` merged in (one level deep)."""
    out = dict(base)
    for k, v in changes.items():
        out[k] = {**out.get(k, {}), **v} if isinstance(v, dict) else v
    return out


def run(out: Path, fast: bool = False) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    from ttbsense import Scenario, load_scenario, simulate
    from ttbsense.plots import save_figures

    scenario = load_scenario(SCENARIO)
    if fast:
        scenario = Scenario.from_dict(merged(scenario.source, FAST))
    result = simulate(scenario)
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
    figures = save_figures(result, FAST_FIGURES if fast else "all", out, dpi=60 if fast else 150)
    for p in figures:
        print(f"  wrote {p}")
    return {"result": result, "summary": s, "figures": figures}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="output folder")
    parser.add_argument("--fast", action="store_true", help="fast settings (also TTBSENSE_FAST=1)")
    args = parser.parse_args(argv)
    run(args.out, fast=args.fast or os.environ.get("TTBSENSE_FAST") == "1")
    return 0


if __name__ == "__main__":
    sys.exit(main())
