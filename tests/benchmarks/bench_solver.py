"""Solver benchmark: prints build, solve and post-processing times, steps/s and DOFs.

    python tests/benchmarks/bench_solver.py [--repeat 3] [--baseline-steps 150]

Cases: the TTB-2D illustrative example and the 8-car ICE3 at 300 km/h. The baseline is the
TTB-2D way (`ttbsense.solver.reference`: the whole coupled system assembled and LU-factorised at
every step), timed over the first steps of the TTB-2D example and scaled to the full run.
TTB-2D itself takes 20–35 s for the example in Octave on this kind of machine (B00 24.9 s).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

from ttbsense.scenario import load_scenario
from ttbsense.simulation import build, simulate
from ttbsense.solver.reference import simulate_reference

SCENARIOS = Path(__file__).parents[2] / "scenarios"
CASES = {"TTB-2D example": "ttb2d_example.toml", "ICE3 8 cars, 300 km/h": "ice3_300kmh.toml",
         "healthy track (FRA 5)": "damage_healthy_reference.toml",
         "3 hanging sleepers, 2 mm (FRA 5)": "hanging_sleepers_before_bridge.toml",
         "TTB-2D example, Hertzian contact": "ttb2d_example_hertz.toml"}


def bench_case(label: str, file: str, repeat: int) -> dict:
    scenario = load_scenario(SCENARIOS / file)
    t0 = time.perf_counter()
    first = simulate(scenario)
    first_s = time.perf_counter() - t0
    best = first
    for _ in range(repeat):                         # keep one result alive at a time
        r = simulate(scenario)
        if r.wall_time_s < best.wall_time_s:
            best = r
        del r
    t = best.timings_s
    solve = sum(t.get(k, 0.0) for k in ("setup", "factorize", "schur", "integrate"))
    print(f"\n{label} ({file})")
    print(f"  DOFs {best.n_dofs}, steps {best.n_steps}, dt {best.dt_s * 1e3:.4f} ms")
    print(f"  end-to-end {best.wall_time_s:.3f} s (best of {repeat}; a first run took {first_s:.3f} s)")
    print(f"    build model        {t['build'] * 1e3:8.1f} ms")
    print(f"    factorise, A₀⁻¹ cols {t['factorize'] * 1e3:6.1f} ms")
    print(f"    wheels, static state, Schur {(t['setup'] + t.get('schur', 0.0)) * 1e3:.1f} ms")
    print(f"    time stepping      {t['integrate'] * 1e3:8.1f} ms  "
          f"({best.n_steps / t['integrate']:,.0f} steps/s, {t['integrate'] / best.n_steps * 1e6:.1f} µs/step)")
    print(f"    post-processing    {t['postprocess'] * 1e3:8.1f} ms")
    print(f"  solve total {solve:.3f} s")
    return {"scenario": scenario, "wall": best.wall_time_s, "steps": best.n_steps}


def bench_baseline(case: dict, steps: int) -> None:
    scenario = case["scenario"]
    model = build(scenario)
    t0 = time.perf_counter()
    simulate_reference(model.infrastructure, model.train, model.profile, scenario.solver, steps=steps)
    per_step = (time.perf_counter() - t0) / (steps - 1)
    full = per_step * (case["steps"] - 1)
    print(f"\nBaseline (assemble + sparse LU every step, as TTB-2D): {per_step * 1e3:.2f} ms/step "
          f"over {steps} steps -> {full:.1f} s for the full TTB-2D example")
    print(f"  speed-up of ttbsense end-to-end over the baseline: {full / case['wall']:.0f}x; "
          f"over TTB-2D in Octave (24.9 s): {24.9 / case['wall']:.0f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--baseline-steps", type=int, default=150)
    args = parser.parse_args()
    print(f"ttbsense solver benchmark on {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}")
    for file in CASES.values():                        # load the compiled kernels for every path
        simulate(load_scenario(SCENARIOS / file))
    results = {label: bench_case(label, file, args.repeat) for label, file in CASES.items()}
    ratio = results["3 hanging sleepers, 2 mm (FRA 5)"]["wall"] / results["healthy track (FRA 5)"]["wall"]
    print(f"\nHanging sleepers: {ratio:.2f}x the healthy crossing (the issue allows 2x)")
    ratio = results["TTB-2D example, Hertzian contact"]["wall"] / results["TTB-2D example"]["wall"]
    print(f"Hertzian contact: {ratio:.2f}x the bonded TTB-2D example (the issue allows 3x)")
    bench_baseline(results["TTB-2D example"], args.baseline_steps)


if __name__ == "__main__":
    main()
