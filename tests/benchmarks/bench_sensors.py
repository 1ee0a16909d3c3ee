"""Sensor benchmark: time of the measurement chains against the crossing they sample.

    python tests/benchmarks/bench_sensors.py

The issue's budget: sampling ~20 sensors adds less than 20 % to the crossing's time.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from ttbsense.scenario import load_scenario
from ttbsense.sensors import observe
from ttbsense.simulation import simulate

SCENARIO = Path(__file__).parents[2] / "scenarios" / "sensors_drive_by_and_shm.toml"


def main(repeat: int = 5) -> None:
    scenario = load_scenario(SCENARIO)
    bare = dataclasses.replace(scenario, sensors=())
    simulate(scenario)
    crossing = min(simulate(bare).wall_time_s for _ in range(repeat))
    result = simulate(scenario)              # records the track DOFs the track sensors need
    times = []
    for i in range(repeat):
        t0 = time.perf_counter()
        observe(result, scenario.sensors, seed=i)
        times.append(time.perf_counter() - t0)
    chain = min(times)
    print(f"{len(scenario.sensors)} sensors on {scenario.name}: crossing {crossing * 1e3:.1f} ms, "
          f"sensor sampling {chain * 1e3:.1f} ms (+{chain / crossing:.0%} of the crossing; budget 20 %), "
          f"{chain / len(scenario.sensors) * 1e3:.2f} ms per sensor")


if __name__ == "__main__":
    main()
