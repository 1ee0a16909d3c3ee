"""Campaign benchmark: crossings per second per core for the smoke and bridge-damage recipes.

    python tests/benchmarks/bench_campaign.py [--crossings 24] [--workers 2]

The bridge-damage recipe is cut to ``--crossings`` solves. The issue's target is 10 default
crossings/s/core with ~20 sensors and Parquet output.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from ttbsense.campaign import generate, load_recipe

RECIPES = Path(__file__).parents[2] / "datasets"


def bench(name: str, workers: int, crossings: int | None) -> None:
    recipe = load_recipe(RECIPES / f"{name}.toml")
    if crossings:
        recipe = dataclasses.replace(recipe, crossings=crossings)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        s = generate(recipe, Path(tmp) / name, workers=workers, progress=False)
        wall = time.perf_counter() - t0
    n = recipe.crossings * recipe.noise_realisations
    print(f"{name}: {recipe.crossings} solves, {n} crossings on {workers} worker(s) in {wall:.1f} s "
          f"(incl. worker start-up): {n / wall / workers:.2f} crossings/s/core, "
          f"{recipe.crossings / wall / workers:.2f} solves/s/core; failed {s['failed']}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--crossings", type=int, default=24)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    bench("smoke", a.workers, None)
    bench("bridge_damage", a.workers, a.crossings)


if __name__ == "__main__":
    main()
