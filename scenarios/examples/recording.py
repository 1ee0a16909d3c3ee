"""Worked example (e): write a Rerun recording of a crossing and open it.

The crossing of ``scenarios/damage_and_hanging_sleepers.toml`` (a 20 % EI loss, a crack, two
hanging sleepers on the bridge and an unsupported one after it) with the drive-by and bridge
sensor layouts is written to ``OUT/damage_and_hanging_sleepers.rrd``. The script then reads the
file back and lists its entities; to look at it, open the viewer (it needs a display):

    ttbsense view OUT/damage_and_hanging_sleepers.rrd      # or: rerun OUT/....rrd

    python scenarios/examples/recording.py out/example_e [--fast]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))   # _common.py, also when loaded by path
from _common import cli, merged  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[1] / "damage_and_hanging_sleepers.toml"
SENSORS = {"layouts": ["drive_by", "bridge_shm"], "seed": 7}
FAST = {"geometry": {"approach_length_m": 6.0, "after_length_m": 3.0},
        "solver": {"max_frequency_hz": 200.0}}


def run(out: Path, fast: bool = False) -> dict:
    from rerun.chunk import RrdReader

    from ttbsense import Scenario, load_scenario, simulate, write_recording

    source = merged(load_scenario(SCENARIO).source, {"sensors": SENSORS})
    if fast:
        source = merged(source, FAST)
    result = simulate(Scenario.from_dict(source))
    path = write_recording(result, out / f"{result.scenario.name}.rrd", recording_id="example-e",
                           frame_rate_hz=10 if fast else 25)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    entities = sorted({chunk.entity_path for chunk in RrdReader(path).stream()})
    for e in entities:
        print(f"  {e}")
    print(f"open it: ttbsense view {path}")
    return {"result": result, "path": path, "entities": entities}


if __name__ == "__main__":
    sys.exit(cli(run, __doc__))
