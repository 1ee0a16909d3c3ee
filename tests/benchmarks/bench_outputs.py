"""Output benchmark: writing the one-crossing Parquet dataset and the .rrd recording against the
crossing's own time (the issue's budget: both together add less than 30 %).

    python tests/benchmarks/bench_outputs.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from ttbsense.scenario import load_scenario
from ttbsense.simulation import simulate
from ttbsense.writers.parquet import Crossing, write_dataset
from ttbsense.writers.rerun import write_recording

SCENARIO = Path(__file__).parents[2] / "scenarios" / "sensors_drive_by_and_shm.toml"


def best(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    scenario = load_scenario(SCENARIO)
    result = simulate(scenario)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        write_recording(result, tmp / "warm.rrd")                  # imports rerun once
        crossing = best(lambda: simulate(scenario))
        parquet = best(lambda: write_dataset(tmp / "ds", [Crossing(0, "train", result)]))
        rrd = best(lambda: write_recording(result, tmp / "x.rrd"))
        size = (tmp / "x.rrd").stat().st_size
    print(f"{scenario.name} ({len(scenario.sensors)} sensors): crossing {crossing * 1e3:.0f} ms, "
          f"Parquet {parquet * 1e3:.0f} ms (+{parquet / crossing:.0%}), .rrd {rrd * 1e3:.0f} ms "
          f"(+{rrd / crossing:.0%}, {size / 2**20:.2f} MiB); both +{(parquet + rrd) / crossing:.0%} "
          "(budget 30 %)")


if __name__ == "__main__":
    main()
