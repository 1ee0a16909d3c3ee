"""Vertical rail-irregularity profiles: smooth, synthesized from a PSD (TTB-2D §7.2), or from a file."""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from ttbsense.catalog.psds import IrregularityPSD, get_psd
from ttbsense.errors import ScenarioError, require

_SUFFIXES = (".csv", ".parquet")
_ELEVATION_COLUMNS = ("r_m", "elevation_m")


def _grid(x, h, x_label: str, h_label: str) -> tuple[np.ndarray, np.ndarray]:
    """Validated read-only float copies of a profile grid (≥ 2 points, finite, x strictly increasing)."""
    x, h = (np.array(v, dtype=float).reshape(-1) if np.ndim(v) else np.array([v], float) for v in (x, h))
    require(x.size >= 2, x_label, f"{x.size} point(s)", "at least 2 points")
    require(h.size == x.size, h_label, f"{h.size} values", f"as many values as {x_label} ({x.size})")
    for a, label in ((x, x_label), (h, h_label)):
        bad = np.flatnonzero(~np.isfinite(a))
        require(bad.size == 0, label, f"non-finite value at index {bad[0] if bad.size else ''}", "finite numbers")
    steps = np.flatnonzero(np.diff(x) <= 0)
    require(steps.size == 0, x_label, f"not increasing at index {steps[0] + 1 if steps.size else ''}",
            "strictly increasing values")
    for a in (x, h):
        a.setflags(write=False)
    return x, h


@dataclass(frozen=True, eq=False)
class Profile:
    """Rail vertical profile r(x) [m], positive up, on a strictly increasing track grid x_m [m]."""

    x_m: np.ndarray
    elevation_m: np.ndarray
    source: str  # e.g. "psd:FRA6", "file:path", "smooth"
    seed: int | None = None

    def __post_init__(self):
        x, h = _grid(self.x_m, self.elevation_m, "profile.x_m", "profile.elevation_m")
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "elevation_m", h)

    @cached_property
    def _pchip(self) -> PchipInterpolator:
        return PchipInterpolator(self.x_m, self.elevation_m, extrapolate=False)

    @cached_property
    def _cubic(self) -> CubicSpline:
        return CubicSpline(self.x_m, self.elevation_m, extrapolate=False)

    def evaluate(self, x, derivative: int = 0, method: str = "pchip") -> np.ndarray:
        """r(x) [m], dr/dx [-] or d²r/dx² [1/m] at x [m].

        ``method``: "pchip" (shape preserving, TTB-2D's) or "cubic" (C² spline, whose second
        derivative is continuous: the choice for r̈ = v²·r''). Outside [x_0, x_last] the value is
        held at the end value and the derivatives are 0.
        """
        require(derivative in (0, 1, 2) and not isinstance(derivative, bool), "derivative", derivative, "0, 1 or 2")
        return self.evaluate_all(x, method)[derivative]

    def evaluate_all(self, x, method: str = "pchip") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(r, dr/dx, d²r/dx²) at x (`evaluate`), locating each point once: on its piece
        [x_i, x_i+1) of the interpolant, with d = x − x_i, r = ((c₀d + c₁)d + c₂)d + c₃."""
        require(method in ("pchip", "cubic"), "method", method, "'pchip' or 'cubic'")
        x = np.asarray(x, dtype=float)
        pp = self._pchip if method == "pchip" else self._cubic
        breaks, c = pp.x, pp.c
        i = np.clip(np.searchsorted(breaks, x, side="right") - 1, 0, len(breaks) - 2)
        d = np.clip(x, breaks[0], breaks[-1]) - breaks[i]
        c0, c1, c2, c3 = c[0, i], c[1, i], c[2, i], c[3, i]
        off = (x < breaks[0]) | (x > breaks[-1])
        r = np.where(x <= breaks[0], self.elevation_m[0],
                     np.where(x >= breaks[-1], self.elevation_m[-1], ((c0 * d + c1) * d + c2) * d + c3))
        r1 = np.where(off, 0.0, (3.0 * c0 * d + 2.0 * c1) * d + c2)
        r2 = np.where(off, 0.0, 6.0 * c0 * d + 2.0 * c1)
        return r, r1, r2


def _positive(value, field_name: str) -> float:
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    require(ok and 0 < value < math.inf, field_name, value, "finite > 0")
    return float(value)


def smooth_profile(length_m: float) -> Profile:
    """Perfectly smooth rail, r ≡ 0 on [0, length_m]."""
    return Profile(np.array([0.0, _positive(length_m, "irregularity.length_m")]), np.zeros(2), "smooth")


def synthesize_profile(psd: IrregularityPSD | str, length_m: float, dx_m: float = 0.01,
                       rng: np.random.Generator | None = None, uniform_draws=None,
                       seed: int | None = None) -> Profile:
    """Random-phase profile from a one-sided PSD, as TTB-2D §7.2 (steps 2-7).

    x_k = k dx, n_x = floor(L/dx + 1e-9) + 1, N = 2^ceil(log2 n_x), bins n_m = m/(N dx) kept in the
    PSD band, P_m = S_m/2 mirrored, A_m = sqrt(P_m N/dx), phases 2π u_m (m = 1..N/2-1, Hermitian),
    h = Re(ifft(A e^{iφ}))[:n_x]; i.e. h(x) = Σ sqrt(2 S_m Δn) cos(2π n_m x + φ_m).
    The N/2-1 uniforms u come from ``uniform_draws`` if given, else ``rng`` (np.random.Generator),
    else np.random.default_rng(seed). ``seed`` is recorded in the Profile.
    """
    psd = get_psd(psd)
    length = _positive(length_m, "irregularity.length_m")
    dx = _positive(dx_m, "irregularity.dx_m")
    require(dx <= length, "irregularity.dx_m", dx_m, f"<= length_m = {length_m!r}")
    n_x = math.floor(length / dx + 1e-9) + 1
    N = 1 << (n_x - 1).bit_length()
    half = N // 2
    if uniform_draws is not None:
        u = np.asarray(uniform_draws, dtype=float)
        require(u.shape == (half - 1,), "irregularity.uniform_draws", f"shape {u.shape}", f"shape ({half - 1},)")
        require(bool(np.all((u >= 0) & (u <= 1))), "irregularity.uniform_draws", "values outside [0, 1]",
                "values in [0, 1]")
    else:
        if rng is None:
            rng = np.random.default_rng(seed)
        require(isinstance(rng, np.random.Generator), "irregularity.rng", rng, "a numpy.random.Generator")
        u = rng.random(half - 1)
    m = np.arange(half + 1)
    P = psd.band_density(m / (N * dx)) / 2
    P[0] = P[half] = 0.0
    phase = np.zeros(half + 1)
    phase[1:half] = 2 * np.pi * u
    spectrum = np.zeros(N, dtype=complex)
    spectrum[: half + 1] = np.sqrt(P * N / dx) * np.exp(1j * phase)
    spectrum[half + 1:] = np.conj(spectrum[1:half][::-1])
    h = np.real(np.fft.ifft(spectrum))[:n_x]
    return Profile(np.arange(n_x) * dx, h, f"psd:{psd.name}", seed)


MAX_PROFILE_BYTES = 128 * 2**20    # read before any parsing: a larger file is refused by its size


def _read_columns(path: Path) -> tuple[list[str], Callable[[str], np.ndarray]]:
    """Column names and a reader(name) -> array for a .csv or .parquet file."""
    if path.suffix.lower() == ".csv":
        with path.open(newline="", encoding="utf-8-sig") as fh:
            header = [c.strip().strip('"') for c in fh.readline().strip().split(",")]
        return header, lambda col: np.loadtxt(path, delimiter=",", skiprows=1, usecols=header.index(col),
                                              dtype=float, ndmin=1)
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    return list(table.column_names), lambda col: table.column(col).to_numpy(zero_copy_only=False).astype(float)


def load_profile(path: str | Path) -> Profile:
    """Profile from a .csv (header line) or .parquet file with columns x_m and r_m (or elevation_m)."""
    path = Path(path)
    where = f"profile file {str(path)!r}"
    require(path.suffix.lower() in _SUFFIXES, where, path.suffix, "a .csv or .parquet file")
    require(path.is_file(), where, "no such file", "an existing file")
    size = path.stat().st_size
    require(size <= MAX_PROFILE_BYTES, where, f"{size / 2**20:.0f} MiB", f"at most {MAX_PROFILE_BYTES / 2**20:g} MiB "
            "(a profile sampled every 1 cm over 100 km; resample it or cut it to the model's length)")
    try:
        columns, read = _read_columns(path)
    except Exception as err:  # unreadable / corrupt file
        raise ScenarioError(f"{where}: cannot read ({err}); allowed: a .csv or .parquet table.") from None
    found = [c for c in _ELEVATION_COLUMNS if c in columns]
    require("x_m" in columns, where, f"columns {columns}", "a column 'x_m'")
    require(len(found) == 1, where, f"columns {columns}", "exactly one of the columns 'r_m' or 'elevation_m'")
    arrays = []
    for col in ("x_m", found[0]):
        try:
            arrays.append(read(col))
        except (ValueError, TypeError) as err:
            raise ScenarioError(f"{where}: column {col!r}: cannot parse numbers ({err}); allowed: numbers.") from None
    x, h = _grid(*arrays, f"{where}: column 'x_m'", f"{where}: column {found[0]!r}")
    return Profile(x, h, f"file:{path}")


__all__ = ["Profile", "smooth_profile", "synthesize_profile", "load_profile"]
