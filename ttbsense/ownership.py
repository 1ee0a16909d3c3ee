"""Dataset folders that ttbsense owns: a marker, a lock, a fingerprint and a completion flag.

- ``ttbsense.json`` (the marker): ``{"format": "ttbsense-dataset", "fingerprint": …, "complete":
  …}``. A folder is a ttbsense dataset only if it has one; ``generate`` and ``write_dataset``
  refuse a non-empty folder without it (nothing in it is touched), a resume refuses a folder
  whose fingerprint (SHA-256 of the resolved recipe and plan) differs, and readers refuse a
  dataset whose ``complete`` is false.
- ``.ttbsense.lock``: created exclusively by the run writing into the folder, holding its pid and
  host name; a second run refuses while that process lives (a lock left by a killed run on this
  host is stale and taken over).
- Only files of the dataset's own layout (`OWNED`) are ever deleted.
"""

from __future__ import annotations

import json
import logging
import os
import re
import socket
import time
from contextlib import contextmanager

from . import __version__
from .errors import ScenarioError
from .storage import Store

log = logging.getLogger(__name__)

MARKER = "ttbsense.json"
LOCK = ".ttbsense.lock"
FORMAT = "ttbsense-dataset"
LEGACY = ("manifest.parquet", "crossings.parquet")   # written before the marker existed
#: Relative paths of the files a dataset owns (the only ones ``restart`` or a rewrite deletes).
OWNED = re.compile(r"(ttbsense\.json|manifest\.parquet|crossings\.parquet|sensors\.parquet|README\.md"
                   r"|data/[^/]+-\d{5,}-of-\d{5,}\.parquet|parts/(signals|labels)-\d{6,}\.parquet"
                   r"|\.campaign/manifest\.pq|\.campaign/parts/(signals|labels)-\d{6,}\.pq"
                   r"|recordings/crossing-\d{5,}\.rrd|fields/crossing-\d{5,}\.parquet)")
#: (``manifest.parquet`` and ``parts/``: the campaign state of datasets written before ``.campaign/``)
OWNED_FOLDERS = ("data", "parts", ".campaign/parts", ".campaign", "recordings", "fields")
UNREADABLE_LOCK_STALE_S = 60.0   # a lock file without a readable owner this old is stale


class DatasetFolderError(ScenarioError):
    """A dataset folder that cannot be used as asked (foreign, other recipe, busy, incomplete)."""


def fingerprint(parts) -> str:
    """SHA-256 of a sequence of JSON-able parts (hashed one by one: memory stays flat)."""
    import hashlib

    h = hashlib.sha256()
    for p in parts:
        h.update(json.dumps(p, sort_keys=True, default=str).encode())
        h.update(b"\n")
    return h.hexdigest()


def read_marker(store: Store) -> dict | None:
    """The folder's marker, or None if it has none (a damaged one counts as incomplete)."""
    if not store.exists(MARKER):
        return None
    try:
        marker = json.loads(_read_text(store, MARKER))
        if not isinstance(marker, dict) or marker.get("format") != FORMAT:
            raise ValueError("not a ttbsense marker")
        return marker
    except (ValueError, OSError, UnicodeDecodeError) as err:
        log.warning("%s: %s is unreadable (%s); treating the dataset as incomplete", store, MARKER, err)
        return {"format": FORMAT, "fingerprint": None, "complete": False, "damaged": True}


def write_marker(store: Store, fingerprint: str | None, complete: bool, **info) -> None:
    store.write_text(MARKER, json.dumps({"format": FORMAT, "fingerprint": fingerprint, "complete": complete,
                                         "generator": f"ttbsense {__version__}", **info}, indent=1) + "\n")


def entries(store: Store) -> list[str]:
    """Names directly in the folder (empty if it does not exist); an existing file is an error."""
    if store.is_local:
        if store.base.exists() and not store.base.is_dir():
            raise DatasetFolderError(f"dataset folder: {str(store)!r} is a file; allowed: a folder "
                                     "(new or a ttbsense dataset)")
        return sorted(os.listdir(store.base)) if store.base.is_dir() else []
    import pyarrow.fs as pafs

    infos = store.fs.get_file_info(pafs.FileSelector(store.base, allow_not_found=True))
    return sorted(i.base_name for i in infos)


def owned_files(store: Store) -> list[str]:
    """The dataset's own files now in the folder (relative paths)."""
    found = [n for n in entries(store) if OWNED.fullmatch(n)]
    for folder in OWNED_FOLDERS:
        found += [p for p in store.list(folder, suffix="") if OWNED.fullmatch(p)]
    return found


def remove_owned(store: Store) -> int:
    """Delete the dataset's own files (and its folders if they end up empty); others stay."""
    files = owned_files(store)
    for rel in files:
        if rel != MARKER:
            store.delete(rel)
    store.delete(MARKER)                                   # last: until then it is still ours
    if store.is_local:
        for folder in OWNED_FOLDERS:
            try:
                store.path(folder).rmdir()
            except OSError:
                pass                                       # absent, or holds a foreign file
    return len(files)


def claim(store: Store, fp: str | None, *, restart: bool = False, command: str = "") -> None:
    """Make ``store`` this dataset's folder, or refuse before anything in it changes.

    New or empty folder: taken. A ttbsense dataset with the same fingerprint: resumed. Another
    fingerprint (``fp`` None: always another): refused unless ``restart`` (its own files are
    removed, foreign ones stay). A non-empty folder without a marker: refused (nothing deleted).
    ``command``: what the user reruns, for the messages."""
    names = [n for n in entries(store) if n != LOCK]
    marker = read_marker(store)
    how = f" (e.g. `{command} --restart`)" if command else ""
    if names and marker is None:
        if not any(n in LEGACY for n in names):
            raise DatasetFolderError(
                f"dataset folder: {str(store)!r} is not empty and is not a ttbsense dataset (no "
                f"{MARKER}; it holds {', '.join(names[:5])}{', …' if len(names) > 5 else ''}); allowed: "
                "a new or empty folder, or a ttbsense dataset to resume. Nothing was changed; choose "
                "another --out")
        if not restart:
            raise DatasetFolderError(
                f"dataset folder: {str(store)!r} was written by an older ttbsense (no {MARKER}), so "
                f"it cannot be checked against this recipe; start over{how}, which removes only the "
                "dataset's own files, or choose another --out")
    elif marker is not None and (fp is None or marker.get("fingerprint") != fp):
        if not restart:
            what = ("its marker is damaged" if marker.get("damaged") else
                    "it was written by another recipe or plan (fingerprint "
                    f"{str(marker.get('fingerprint'))[:12]} here, {str(fp)[:12]} now)")
            raise DatasetFolderError(
                f"dataset folder: {str(store)!r} cannot be resumed: {what}; start over{how}, which "
                "removes only the dataset's own files, or choose another --out")
    if restart and (marker is not None or names):
        log.info("%s: starting over, %d of the dataset's files removed", store, remove_owned(store))
    write_marker(store, fp, False)


def check_complete(store: Store) -> None:
    """Raise unless the folder's dataset is complete (a dataset without a marker is taken as is)."""
    marker = read_marker(store)
    if marker is not None and not marker.get("complete"):
        busy = " (a run is writing it now)" if _live_owner(store) else ""
        raise DatasetFolderError(
            f"dataset: {str(store)!r} is incomplete{busy}: its generation stopped before the end. Rerun "
            "the same `ttbsense generate RECIPE --out DIR` to finish it, or open it with "
            "open_dataset(root, allow_incomplete=True) to read what is there")


def _read_text(store: Store, rel: str) -> str:
    if store.is_local:
        return store.path(rel).read_text()
    with store.fs.open_input_stream(store.path(rel)) as f:
        return f.read().decode()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _live_owner(store: Store) -> dict | None:
    """The lock's owner if it may still be running, else None (no lock, or a stale one)."""
    if not store.exists(LOCK):
        return None
    try:
        owner = json.loads(_read_text(store, LOCK))
        pid, host = int(owner["pid"]), str(owner["hostname"])
    except (ValueError, KeyError, TypeError, OSError):
        age = time.time() - store.path(LOCK).stat().st_mtime if store.is_local else 0.0
        return None if age > UNREADABLE_LOCK_STALE_S else {"pid": "?", "hostname": "?"}
    if host == socket.gethostname() and not _alive(pid):
        return None
    return owner


@contextmanager
def locked(store: Store):
    """Hold the folder's lock for the block; refuse if another live run holds it."""
    entries(store)                                          # an --out that is a file fails here
    me = json.dumps({"pid": os.getpid(), "hostname": socket.gethostname(), "started": time.time()})
    for _ in range(2):
        if _try_create(store, me):
            break
        owner = _live_owner(store)
        if owner is not None:
            raise DatasetFolderError(
                f"dataset folder: {str(store)!r} is being written by another run (pid {owner['pid']} "
                f"on {owner['hostname']}); allowed: one run per folder. Wait for it, or choose another "
                f"--out; if no such run exists, delete {LOCK} in that folder")
        try:
            stale = _read_text(store, LOCK).strip()[:200]
        except FileNotFoundError:                           # its owner just removed it: try again
            continue
        log.warning("%s: removing a stale lock (%s)", store, stale)
        store.delete(LOCK)
    else:
        raise DatasetFolderError(f"dataset folder: {str(store)!r}: could not take its lock {LOCK}")
    try:
        yield
    finally:
        store.delete(LOCK)


def _try_create(store: Store, text: str) -> bool:
    if store.is_local:
        store.base.mkdir(parents=True, exist_ok=True)
        try:
            fd = os.open(store.path(LOCK), os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            return False
        with os.fdopen(fd, "w") as f:
            f.write(text)
        return True
    if store.exists(LOCK):                     # object stores have no exclusive create: best effort
        return False
    store.write_text(LOCK, text)
    return True
