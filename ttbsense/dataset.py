"""Read a ttbsense Parquet dataset: labels as tables, signals as numpy arrays."""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa
import pyarrow.dataset as ds

from .errors import ScenarioError, unknown_name
from .ownership import check_complete
from .storage import Store
from .writers.parquet import CARD_KEY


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
                clean: bool = False) -> dict[str, np.ndarray]:
        """{sensor id: (n_crossings, n_samples) float32}, crossings in id order."""
        ids = [str(s) for s in self.sensors()["sensor_id"].to_pylist()]
        for s in sensors or []:
            if s not in ids:
                raise unknown_name("dataset sensors", s, ids)
        names = [f"{s}_clean" if clean else s for s in (sensors or ids)]
        tbl = self.table(split, ["crossing_id", *names], filter)
        return {s: tbl[n].combine_chunks().flatten().to_numpy().reshape(tbl.num_rows, -1)
                for s, n in zip(sensors or ids, names)}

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
