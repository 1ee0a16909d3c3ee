"""Where datasets live: a local folder or any filesystem pyarrow understands.

``Store(root)`` takes a local path, a URI that `pyarrow.fs.FileSystem.from_uri` knows
(``s3://bucket/prefix``, ``gs://bucket/prefix``, ``hdfs://host/path``, ``file:///abs/path``) or a
``(pyarrow.fs.FileSystem, path)`` pair (e.g. an fsspec filesystem wrapped in
``pyarrow.fs.PyFileSystem(FSSpecHandler(fs))``). Every write is atomic: a local file goes through
a temporary file and a rename; a remote one is uploaded under a temporary name and then moved
into place (object stores show an object only once it is complete).
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
import uuid
from contextlib import contextmanager
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.fs as pafs
import pyarrow.parquet as pq

from .atomic import atomic_path

COPY_CHUNK_BYTES = 8 * 2**20

log = logging.getLogger(__name__)


class Store:
    """A dataset root; paths below it are relative POSIX strings such as ``"data/train.parquet"``."""

    def __init__(self, root):
        if isinstance(root, Store):
            self.fs, self.base = root.fs, root.base
        elif isinstance(root, tuple):
            fs, base = root
            if not isinstance(fs, pafs.FileSystem):
                raise TypeError(f"root: got {type(fs).__name__}; allowed: (pyarrow.fs.FileSystem, path)")
            self.fs, self.base = fs, str(base).rstrip("/")
        elif isinstance(root, str) and "://" in root:
            self.fs, base = pafs.FileSystem.from_uri(root)
            self.base = base.rstrip("/")
        else:
            self.fs, self.base = None, Path(root)
        self.spec = root if not isinstance(root, Store) else root.spec

    @property
    def is_local(self) -> bool:
        return self.fs is None

    def __str__(self) -> str:
        return str(self.base) if self.is_local else f"{self.fs.type_name}:{self.base}"

    def path(self, rel: str):
        """The local Path (local store) or the path inside the filesystem of ``rel``."""
        return self.base / rel if self.is_local else f"{self.base}/{rel}"

    @contextmanager
    def writing(self, rel: str):
        """Yield a local temporary file; it becomes ``rel`` only if the block succeeds."""
        if self.is_local:
            with atomic_path(self.path(rel)) as tmp:
                yield tmp
            return
        folder = tempfile.mkdtemp(prefix="ttbsense-")
        try:
            tmp = Path(folder) / Path(rel).name
            yield tmp
            final = self.path(rel)
            staging = f"{final}.{uuid.uuid4().hex}.tmp"
            self.fs.create_dir(final.rsplit("/", 1)[0], recursive=True)
            try:
                with open(tmp, "rb") as src, self.fs.open_output_stream(staging) as dst:
                    while chunk := src.read(COPY_CHUNK_BYTES):
                        dst.write(chunk)
                self.fs.move(staging, final)
            except BaseException:
                if self.fs.get_file_info(staging).type == pafs.FileType.File:
                    self.fs.delete_file(staging)
                raise
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    def write_text(self, rel: str, text: str) -> None:
        with self.writing(rel) as tmp:
            tmp.write_text(text)

    def exists(self, rel: str) -> bool:
        if self.is_local:
            return self.path(rel).is_file()
        return self.fs.get_file_info(self.path(rel)).type == pafs.FileType.File

    def list(self, folder: str, suffix: str = ".parquet") -> list[str]:
        """Sorted relative paths of the files directly in ``folder`` that end in ``suffix``."""
        if self.is_local:
            where = self.path(folder)
            names = sorted(p.name for p in where.glob(f"*{suffix}") if p.is_file()) if where.is_dir() else []
        else:
            infos = self.fs.get_file_info(pafs.FileSelector(self.path(folder), allow_not_found=True))
            names = sorted(os.path.basename(i.path) for i in infos
                           if i.type == pafs.FileType.File and i.path.endswith(suffix))
        return [f"{folder}/{n}" for n in names if not n.startswith(".")]

    def delete(self, rel: str) -> None:
        if self.is_local:
            self.path(rel).unlink(missing_ok=True)
        elif self.exists(rel):
            self.fs.delete_file(self.path(rel))

    def readable_parquet(self, rel: str) -> bool:
        """Whether ``rel`` exists and its Parquet footer reads (a truncated file does not)."""
        if not self.exists(rel):
            return False
        try:
            self.parquet_file(rel).metadata
        except (pa.ArrowException, OSError) as err:
            log.warning("%s: %s is damaged (%s); it will be rewritten", self, rel, err)
            return False
        return True

    def read_table(self, rel: str) -> pa.Table:
        return pq.read_table(self.path(rel), filesystem=self.fs)

    def parquet_file(self, rel: str) -> pq.ParquetFile:
        if self.is_local:
            return pq.ParquetFile(self.path(rel))
        return pq.ParquetFile(self.fs.open_input_file(self.path(rel)))

    def dataset(self, rels: list[str]) -> ds.Dataset:
        return ds.dataset([str(self.path(r)) for r in rels], format="parquet", filesystem=self.fs)
