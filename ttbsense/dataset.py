"""Read a ttbsense Parquet dataset: labels as tables, signals as numpy arrays."""

from __future__ import annotations

import json
from typing import NamedTuple

import numpy as np
import pyarrow as pa
import pyarrow.dataset as ds

from .errors import ScenarioError, unknown_name
from .ownership import check_complete
from .storage import Store
from .writers.parquet import CARD_KEY


class Trimmed(NamedTuple):
    """One sensor's records without padding: per crossing its samples and their times [s]."""

    crossing_id: np.ndarray
    t: list[np.ndarray]
    values: list[np.ndarray]


def _rows(column: pa.Array, counts: np.ndarray) -> list[np.ndarray]:
    """The valid samples of each row of a list (or padded fixed-size list) column."""
    flat = column.flatten().to_numpy(zero_copy_only=False)
    if pa.types.is_fixed_size_list(column.type):
        width = column.type.list_size
        return [flat[i * width:i * width + k] for i, k in enumerate(counts)]
    offsets = column.offsets.to_numpy() - column.offsets[0].as_py()
    return [flat[a:b] for a, b in zip(offsets[:-1], offsets[1:])]


class Dataset:
    """A dataset written by ``ttbsense.writers.parquet.write_dataset`` or a campaign, in a local
    folder or on any filesystem pyarrow understands (`ttbsense.storage.Store`)."""

    def __init__(self, root, allow_incomplete: bool = False):
        self.store = Store(root)
        self.root = self.store.base
        if not allow_incomplete:
            check_complete(self.store)
        if not self.store.exists("crossings.parquet"):
            raise ScenarioError(f"dataset: {str(self.store)!r} has no crossings.parquet")

    @property
    def card(self) -> dict:
        return json.loads(self.store.parquet_file("crossings.parquet").metadata.metadata[CARD_KEY.encode()])

    def crossings(self) -> pa.Table:
        return self.store.read_table("crossings.parquet")

    def sensors(self) -> pa.Table:
        return self.store.read_table("sensors.parquet")

    def table(self, split: str | None = None, columns: list[str] | None = None,
              filter=None) -> pa.Table:
        """Signals table (pyarrow), optionally one split, some columns and a pyarrow filter."""
        data = self.store.dataset(self.store.list("data"))
        expr = ds.field("split") == split if split else None
        if filter is not None:
            expr = filter if expr is None else expr & filter
        return data.to_table(columns=columns, filter=expr).sort_by("crossing_id")

    def signals(self, sensors: list[str] | None = None, split: str | None = None, filter=None,
                clean: bool = False, trim: bool = False) -> dict:
        """Per sensor, the crossings' records in crossing id order.

        ``trim=False``: {id: (n_crossings, n_samples) float32}, each row NaN after the crossing's
        own samples. ``trim=True``: {id: `Trimmed`} with per crossing its samples and their times
        ``t = t0 + k / rate_hz`` (equal lengths), no padding."""
        ids = [str(s) for s in self.sensors()["sensor_id"].to_pylist()]
        for s in sensors or []:
            if s not in ids:
                raise unknown_name("dataset sensors", s, ids)
        chosen = sensors or ids
        names = [f"{s}_clean" if clean else s for s in chosen]
        extra = [c for s in chosen for c in (f"{s}_t0_s", f"{s}_n_samples", f"{s}_rate_hz")]
        tbl = self.table(split, ["crossing_id", *names, *extra], filter)
        widths = dict(zip(ids, self.sensors()["n_samples"].to_pylist()))
        out = {}
        for s, n in zip(chosen, names):
            counts = tbl[f"{s}_n_samples"].to_numpy()
            values = _rows(tbl[n].combine_chunks(), counts)
            if not trim:
                padded = np.full((tbl.num_rows, widths[s]), np.nan, np.float32)
                for i, v in enumerate(values):
                    padded[i, :len(v)] = v
                out[s] = padded
                continue
            t0, rate = tbl[f"{s}_t0_s"].to_numpy(), tbl[f"{s}_rate_hz"].to_numpy()
            out[s] = Trimmed(tbl["crossing_id"].to_numpy(), [t0[i] + np.arange(len(v)) / rate[i]
                                                             for i, v in enumerate(values)], values)
        return out

    def polars(self, split: str | None = None):
        """A lazy polars frame over the signal shards."""
        import polars as pl

        if self.store.is_local:
            frame = pl.scan_parquet(str(self.root / "data" / "*.parquet"))
            return frame.filter(pl.col("split") == split) if split else frame
        return pl.from_arrow(self.table(split)).lazy()


def open_dataset(root, allow_incomplete: bool = False) -> Dataset:
    """Open a dataset: a local folder, a URI (``s3://…``) or a (pyarrow filesystem, path) pair.

    An incomplete dataset (its generation stopped before the end) is refused unless
    ``allow_incomplete``: rerunning the same ``ttbsense generate`` finishes it."""
    return Dataset(root, allow_incomplete)
