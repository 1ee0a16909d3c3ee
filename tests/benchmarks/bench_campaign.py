"""Campaign benchmark: crossings per second per core for the smoke and bridge-damage recipes.

    python tests/benchmarks/bench_campaign.py [--crossings 24] [--workers 2]

The bridge-damage recipe is cut to ``--crossings`` solves. With several workers it also prints the
rate without the workers' start-up (spawn, imports, loading the compiled kernels), measured
separately. The aim is 10 default crossings/s/core with ~20 sensors and Parquet output.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from ttbsense.campaign import generate, load_recipe

RECIPES = Path(__file__).parents[2] / "datasets"


def _tiny_solve() -> float:
    t0 = time.perf_counter()
    from ttbsense.campaign import plan, run_tasks

    run_tasks(plan(dataclasses.replace(load_recipe(RECIPES / "smoke.toml"), crossings=1,
                                                  splits={"train": 1.0})))
    return time.perf_counter() - t0


def _probe(_) -> tuple[float, float]:
    """A fresh worker's first tiny solve (with imports and loading the cached kernels) and its
    second (the solve alone)."""
    return _tiny_solve(), _tiny_solve()


def start_up_s(workers: int) -> float:
    """Wall time for ``workers`` spawned processes to be ready to solve (spawn, imports, kernels)."""
    if workers <= 1:
        return 0.0
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    t0 = time.perf_counter()
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        times = list(pool.map(_probe, range(workers)))
    wall = time.perf_counter() - t0
    return wall - sum(second for _, second in times) / len(times)


def bench(name: str, workers: int, crossings: int | None, start_s: float) -> None:
    recipe = load_recipe(RECIPES / f"{name}.toml")
    if crossings:
        recipe = dataclasses.replace(recipe, crossings=crossings, splits={"train": 1.0})   # a part of it
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s = generate(recipe, Path(tmp) / name, workers=workers, progress=False)
        wall = time.perf_counter() - t0
    n = recipe.crossings * recipe.noise_realisations
    print(f"{name}: {recipe.crossings} solves, {n} crossings on {workers} worker(s) in {wall:.1f} s "
          f"(incl. worker start-up): {n / wall / workers:.2f} crossings/s/core, "
          f"{recipe.crossings / wall / workers:.2f} solves/s/core; failed {s['failed']}")
    if start_s:
        steady = wall - start_s
        print(f"  without the {start_s:.1f} s of worker start-up: {n / steady / workers:.2f} crossings/s/core")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--crossings", type=int, default=24)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    start_s = start_up_s(a.workers)
    bench("smoke", a.workers, None, 0.0)
    bench("bridge_damage", a.workers, a.crossings, start_s)


if __name__ == "__main__":
    main()
