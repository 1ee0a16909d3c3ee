"""Reading scenario and recipe TOML files: every failure a `ScenarioError` naming the file."""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import ScenarioError

MAX_TOML_BYTES = 4 * 2**20      # scenario and recipe files are a few kB; measured data goes in profile files
MAX_DEPTH = 32                  # tables and lists nested deeper than any scenario key


def read_toml(path: str | Path, what: str) -> dict:
    """The parsed file; ``what``: "scenario file", "recipe file", … for the messages."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{what}: {str(path)!r} does not exist")
    size = path.stat().st_size
    if size > MAX_TOML_BYTES:
        raise ScenarioError(f"{what} {str(path)!r}: {size} bytes; allowed: at most {MAX_TOML_BYTES} "
                            "(put measured data in a profile file)")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"{what} {str(path)!r}: not UTF-8 text (byte {raw[err.start]:#04x} at "
                            f"offset {err.start}); allowed: a UTF-8 TOML file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{what} {str(path)!r}: invalid TOML ({err})") from None
    except RecursionError:
        raise ScenarioError(f"{what} {str(path)!r}: nested too deeply; allowed: at most {MAX_DEPTH} "
                            "levels of tables and lists") from None
    check_depth(f"{what} {str(path)!r}", data)
    return data


def check_depth(what: str, data, limit: int = MAX_DEPTH) -> None:
    """Refuse tables and lists nested deeper than ``limit`` (iteratively: no recursion)."""
    stack = [(data, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > limit:
            raise ScenarioError(f"{what}: nested {depth} levels deep; allowed: at most {limit} levels of "
                                "tables and lists")
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
        stack.extend((c, depth + 1) for c in children if isinstance(c, (dict, list)))
