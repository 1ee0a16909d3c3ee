"""Worked example (d): generate a small labelled dataset and load it.

Runs the recipe ``datasets/smoke.toml`` (one 12 m bridge site under 6 states, healthy or with a
10-30 % EI loss, one train pass each, drive-by and bridge sensors, 2 noise draws per pass: 12
crossings) into ``OUT/smoke``, then loads it three ways: with polars (lazy scan of the signal
shards), with ttbsense's own reader (padded arrays, or trimmed records with their time vectors)
and, if it is installed, with Hugging Face ``datasets``.

    python scenarios/examples/smoke_dataset.py out/example_d [--fast]

The recipe is already small; ``--fast`` only skips the Rerun recordings. A second run resumes
the finished campaign from its manifest and solves nothing.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))   # _common.py, also when loaded by path
from _common import cli  # noqa: E402

RECIPE = Path(__file__).resolve().parents[2] / "datasets" / "smoke.toml"


def run(out: Path, fast: bool = False) -> dict:
    import numpy as np
    import polars as pl

    from ttbsense import generate, load_recipe, open_dataset

    root = out / "smoke"
    stats = generate(load_recipe(RECIPE), root, workers=1, progress=False,
                     recordings=0 if fast else 2)
    print(f"generated {stats['splits']} crossings from {stats['solves']} solves into {root}")

    # polars: one row per crossing, labels beside float32 lists of each crossing's own samples
    frame = pl.scan_parquet(str(root / "data" / "*.parquet"))
    damaged = frame.filter(pl.col("damaged")).select("crossing_id", "state_id", "damage_location_m",
                                                     "damage_severity", "strain_L2").collect()
    peaks = damaged.select(pl.col("strain_L2").list.min()).to_series().to_list()   # no padding to skip
    print(f"polars: {damaged.height} damaged crossings of states {sorted(set(damaged['state_id']))}, "
          f"strain_L2 minima {np.round(np.array(peaks) * 1e6, 1).tolist()} µε")
    everything = frame.collect()

    # ttbsense's reader: labels, sensor table and signals as numpy arrays
    ds = open_dataset(root)
    signals = ds.signals(["bridge_acc_L2", "axle_box_acc_w0"], split="train")     # NaN-padded
    print("ttbsense: " + ", ".join(f"{k} {v.shape}" for k, v in signals.items())
          + f"; sensors {ds.sensors()['sensor_id'].to_pylist()}")
    trimmed = ds.signals(["strain_L2"], split="test", trim=True)["strain_L2"]    # per crossing t, values
    for cid, t, v in zip(trimmed.crossing_id, trimmed.t, trimmed.values):
        print(f"  crossing {cid}: {len(v)} samples from t = {t[0]:.3f} to {t[-1]:.3f} s")

    # Hugging Face datasets (optional): the splits from the file names, the card's configs
    hf = None
    spec = importlib.util.find_spec("datasets")
    if spec is not None and spec.origin is not None:     # not the repository's datasets/ folder
        import datasets

        datasets.disable_progress_bars()
        hf = datasets.load_dataset("parquet", data_dir=str(root / "data"),
                                   cache_dir=str(out / "hf_cache"))
        print("datasets: " + ", ".join(f"{k} {v.num_rows} rows" for k, v in hf.items()))
    else:
        print("datasets: not installed (pip install datasets)")
    return {"root": root, "stats": stats, "frame": everything, "damaged": damaged,
            "signals": signals, "trimmed": trimmed, "hf": hf}


if __name__ == "__main__":
    sys.exit(cli(run, __doc__))
