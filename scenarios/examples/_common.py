"""Plumbing shared by the worked examples (not an example itself): the command line, scenario
tables merged into a loaded scenario, and writing figures.

Each example imports it from beside itself, so it runs as ``python scenarios/examples/NAME.py
OUT [--fast]`` and can be loaded from its file (as the test suite does).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def cli(run, doc: str, argv: list[str] | None = None) -> int:
    """Parse ``OUT [--fast]`` (``--fast`` also from ``TTBSENSE_FAST=1``) and call
    ``run(out, fast=...)``; the first line of ``doc`` describes the script. Returns 0."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("out", type=Path, help="output folder")
    parser.add_argument("--fast", action="store_true", help="fast settings (also TTBSENSE_FAST=1)")
    args = parser.parse_args(argv)
    run(args.out, fast=args.fast or os.environ.get("TTBSENSE_FAST") == "1")
    return 0


def merged(base: dict, changes: dict) -> dict:
    """``base`` (a scenario's tables) with the tables of ``changes`` merged in, one level deep."""
    out = dict(base)
    for k, v in changes.items():
        out[k] = {**out.get(k, {}), **v} if isinstance(v, dict) else v
    return out


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (the examples only write files)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_dpi(fast: bool) -> int:
    """Resolution of the PNG files: low with ``--fast``."""
    return 60 if fast else 150


def save_figure(fig, path: Path, fast: bool) -> Path:
    """Write ``fig`` as ``path`` (PNG), close it and say so."""
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=figure_dpi(fast))
    plt.close(fig)
    print(f"  wrote {path}")
    return path
