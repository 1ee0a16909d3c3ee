"""Results of one crossing, with every output TTB-2D gives, and the JSON summary.

Conventions: displacements positive up (negative = downward, as TTB-2D); bending moment positive
sagging; contact forces positive in compression (TTB-2D prints them negative) and including the
wheel inertia term −m_w·r̈ that TTB-2D's output leaves out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .linalg.modes import lowest_frequencies_hz
from .model import Infrastructure

@dataclass(frozen=True, eq=False)
class BridgeResponse:
    """Bridge fields at the nodes (n_nodes, nt); x is bridge-local (0 = left end)."""

    x_m: np.ndarray
    disp_m: np.ndarray
    rotation_rad: np.ndarray
    rotation_accel_rad_s2: np.ndarray
    vel_m_s: np.ndarray
    accel_m_s2: np.ndarray
    bending_moment_Nm: np.ndarray
    shear_N: np.ndarray
    static_disp_m: np.ndarray | None              # quasi-static parts: None in campaign solves
    static_bending_moment_Nm: np.ndarray | None   # (`CrossingRunner.run(quasi_static=False)`)
    static_shear_N: np.ndarray | None
    frequencies_hz: np.ndarray        # bare beam on its supports


@dataclass(frozen=True, eq=False)
class SectionResponse:
    """Histories (nt,) at a bridge section x (bridge-local): displacement, velocity and
    acceleration by FE interpolation, bending moment and shear linearly between nodes."""

    x_m: float
    disp_m: np.ndarray
    static_disp_m: np.ndarray | None          # None when the solve skipped the quasi-static part
    vel_m_s: np.ndarray
    accel_m_s2: np.ndarray
    bending_moment_Nm: np.ndarray
    static_bending_moment_Nm: np.ndarray | None
    shear_N: np.ndarray
    static_shear_N: np.ndarray | None


@dataclass(frozen=True, eq=False)
class VehicleResponse:
    """One vehicle: DOF histories (nt, n_dofs) named by ``dof_names``, and its wheels (nt, n_wheels)."""

    name: str
    dof_names: tuple[str, ...]
    disp: np.ndarray
    vel: np.ndarray
    accel: np.ndarray
    wheel_x_m: np.ndarray
    wheel_on_bridge: np.ndarray
    contact_force_N: np.ndarray           # compression positive, incl. −m_w·r̈
    wheel_disp_m: np.ndarray              # rail under the wheel + irregularity
    wheel_accel_m_s2: np.ndarray          # d²/dt² along the moving contact point
    irregularity_m: np.ndarray
    irregularity_accel_m_s2: np.ndarray
    static_wheel_load_N: np.ndarray       # (4,) compression positive
    frequencies_hz: np.ndarray

    @property
    def contact_lost(self) -> bool:
        return bool((self.contact_force_N < 0).any())


@dataclass(frozen=True, eq=False)
class SleeperResponse:
    """Support force under one sleeper (compression positive, N), for hanging sleepers and their
    neighbours; ``from_bridge`` counts sleepers from the bridge's first (negative before it).

    ``opening_m`` = u_sleeper − u_below + g (up positive; below: the ballast mass, or the deck on
    the bridge): how far the sleeper is from closing its gap g; > 0 open, ≤ 0 touching (then
    −opening_m = p, the penetration, for a normal sleeper the support's compression). A hanging
    sleeper carries force only while p > 0 and k·p + c·ṗ > 0. Infinite for an unsupported one.
    """

    from_bridge: int
    x_m: float                     # track coordinate
    hanging: bool
    gap_m: float                   # 0 for a normal sleeper; inf = unsupported
    force_N: np.ndarray            # (nt,)
    in_contact: np.ndarray         # (nt,) bool
    opening_m: np.ndarray          # (nt,) u_sleeper − u_below + gap_m

    def contact_times_s(self, t_s: np.ndarray) -> tuple[float, float] | None:
        """First and last time in contact, or None if it never closed."""
        on = np.flatnonzero(self.in_contact)
        return (float(t_s[on[0]]), float(t_s[on[-1]])) if len(on) else None

    def opening_extremes_m(self) -> tuple[float | None, float | None]:
        """(min, max) of ``opening_m``; None for an unsupported sleeper (infinite gap)."""
        if not np.isfinite(self.gap_m):
            return None, None
        return float(self.opening_m.min()), float(self.opening_m.max())

    def record(self) -> dict:
        """The sleeper's figures: position, gap, contact, peak force and opening extremes."""
        lo, hi = self.opening_extremes_m()
        return {"from_bridge": self.from_bridge, "x_m": self.x_m, "hanging": self.hanging,
                "gap_m": self.gap_m if np.isfinite(self.gap_m) else None,
                "in_contact": bool(self.in_contact.any()), "peak_force_N": float(self.force_N.max()),
                "opening_min_m": lo, "opening_max_m": hi}


@dataclass(frozen=True, eq=False)
class TrackFields:
    """Displacement histories (nt, n) [m] of every rail, sleeper, ballast and bridge w DOF, at
    their track coordinates x [m] (``simulate(..., record_track=True)``)."""

    rail_x_m: np.ndarray
    rail_w_m: np.ndarray
    sleeper_x_m: np.ndarray
    sleeper_w_m: np.ndarray
    ballast_x_m: np.ndarray
    ballast_w_m: np.ndarray
    bridge_x_m: np.ndarray
    bridge_w_m: np.ndarray


@dataclass(frozen=True, eq=False)
class Result:
    """A crossing's response."""

    scenario: object
    infrastructure: Infrastructure
    t_s: np.ndarray
    x_front_m: np.ndarray
    dt_s: float
    bridge: BridgeResponse
    sections: tuple[SectionResponse, ...]
    vehicles: tuple[VehicleResponse, ...]
    n_dofs: int
    wall_time_s: float
    timings_s: dict
    irregularity_seed: int | None
    sleepers: tuple[SleeperResponse, ...] = ()
    active_set_passes_max: int = 0
    track: dict = field(default_factory=dict)     # extra recorded track DOFs: dofs, u, v, a
    observations: tuple = ()                      # sensor observations (ttbsense.sensors)
    track_fields: TrackFields | None = None       # the whole track, if recorded (record_track)
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def n_steps(self) -> int:
        return len(self.t_s)

    @property
    def contact_lost(self) -> bool:
        """True if any wheel pulled on the rail (tensile contact force) during the crossing."""
        return any(v.contact_lost for v in self.vehicles)

    def separation_events(self) -> list[dict]:
        """Intervals where a wheel carried no contact force (Hertzian contact lets it separate)."""
        events = []
        for k, veh in enumerate(self.vehicles):
            for w in range(veh.contact_force_N.shape[1]):
                off = np.concatenate([[False], veh.contact_force_N[:, w] <= 0.0, [False]])
                edges = np.flatnonzero(np.diff(off.astype(int)))
                for a, b in zip(edges[::2], edges[1::2]):
                    events.append({"vehicle": k, "wheel": w, "start_s": float(self.t_s[a]),
                                   "end_s": float(self.t_s[b - 1]),
                                   "x_m": float(veh.wheel_x_m[a, w])})
        return events

    def output_sections(self) -> tuple[SectionResponse, ...]:
        """The ``[output] sections_m`` histories, or, when none were asked, the bridge node
        nearest each span's midpoint (midpoints between consecutive supports)."""
        if self.sections:
            return self.sections
        b = self.bridge
        xs = sorted(s.x_m for s in self.infrastructure.supports)
        mids = [0.5 * (a + c) for a, c in zip(xs[:-1], xs[1:])] or [0.5 * float(b.x_m[-1])]

        def row(field, i):
            return None if field is None else field[i]

        out = []
        for i in dict.fromkeys(int(np.argmin(np.abs(b.x_m - m))) for m in mids):
            out.append(SectionResponse(float(b.x_m[i]), b.disp_m[i], row(b.static_disp_m, i), b.vel_m_s[i],
                                       b.accel_m_s2[i], b.bending_moment_Nm[i],
                                       row(b.static_bending_moment_Nm, i), b.shear_N[i],
                                       row(b.static_shear_N, i)))
        return tuple(out)

    def labels(self) -> dict:
        """The crossing's flat label record (ttbsense.labels), with the seed actually drawn, the
        crossing's geometry and the monitored sleepers' opening extremes
        (`SleeperResponse.opening_m`; NaN where a sleeper is unsupported)."""
        from .labels import crossing_geometry, labels

        ext = [h.opening_extremes_m() for h in self.sleepers]
        return {**labels(self.scenario, self.irregularity_seed),
                **crossing_geometry(self.scenario, self.infrastructure.layout),
                "monitored_sleepers_from_bridge": [h.from_bridge for h in self.sleepers],
                "sleeper_opening_min_m": [float("nan") if lo is None else lo for lo, _ in ext],
                "sleeper_opening_max_m": [float("nan") if hi is None else hi for _, hi in ext]}

    def model_frequencies_hz(self, count: int = 3) -> np.ndarray:
        """Lowest natural frequencies of the whole track + bridge model (no vehicles)."""
        key = ("model_frequencies", count)
        if key not in self._cache:
            self._cache[key] = model_frequencies_hz(self.infrastructure, count)
        return self._cache[key]

    def summary(self) -> dict:
        """Figures of merit (SI; displacement negative downward; contact positive compression)."""
        b = self.bridge
        x = b.x_m

        def extreme(field, fn):
            k = np.unravel_index(fn(field), field.shape)
            return float(field[k]), float(x[k[0]])

        dmin, dmin_x = extreme(b.disp_m, np.argmin)
        bmax, bmax_x = extreme(b.bending_moment_Nm, np.argmax)
        amax, amax_x = extreme(np.abs(b.accel_m_s2), np.argmax)
        return {
            "scenario": getattr(self.scenario, "name", None),
            "n_steps": self.n_steps,
            "dt_s": self.dt_s,
            "n_dofs": self.n_dofs,
            "wall_time_s": self.wall_time_s,
            "irregularity_seed": self.irregularity_seed,
            "contact_lost": self.contact_lost,
            "bridge": {
                "length_m": float(x[-1]),
                "disp_min_m": dmin, "disp_min_x_m": dmin_x,
                "static_disp_min_m": _min(b.static_disp_m),
                "bending_moment_max_Nm": bmax, "bending_moment_max_x_m": bmax_x,
                "accel_abs_max_m_s2": amax, "accel_abs_max_x_m": amax_x,
                "shear_max_N": float(b.shear_N.max()), "shear_min_N": float(b.shear_N.min()),
                "frequencies_hz": [float(f) for f in b.frequencies_hz[:3]],
            },
            "model_frequencies_hz": [float(f) for f in self.model_frequencies_hz(3)],
            "sections": [{
                "x_m": s.x_m,
                "disp_min_m": float(s.disp_m.min()),
                "static_disp_min_m": _min(s.static_disp_m),
                "bending_moment_max_Nm": float(s.bending_moment_Nm.max()),
                "static_bending_moment_max_Nm": None if s.static_bending_moment_Nm is None
                else float(s.static_bending_moment_Nm.max()),
                "accel_abs_max_m_s2": float(np.abs(s.accel_m_s2).max()),
            } for s in self.sections],
            "separation_events": self.separation_events(),
            "labels": {k: [_finite(x) for x in v] if isinstance(v, list) else _finite(v)
                       for k, v in self.labels().items()},
            "active_set_passes_max": self.active_set_passes_max,
            "hanging_sleepers": [{
                **{k: v for k, v in h.record().items() if k != "hanging"},
                "contact_times_s": h.contact_times_s(self.t_s),
            } for h in self.sleepers if h.hanging],
            "sleepers": [h.record() for h in self.sleepers],
            "vehicles": [{
                "name": v.name,
                "contact_force_min_N": float(v.contact_force_N.min()),
                "contact_force_max_N": float(v.contact_force_N.max()),
                "body_accel_abs_max_m_s2": float(np.abs(v.accel[:, 0]).max()),
                "frequencies_hz": [float(f) for f in v.frequencies_hz],
            } for v in self.vehicles],
        }


def model_frequencies_hz(infra: Infrastructure, count: int = 3) -> np.ndarray:
    """Lowest natural frequencies [Hz] of the track + bridge (fixed DOFs removed)."""
    free = ~infra.fixed
    return lowest_frequencies_hz(infra.stiffness[free][:, free], infra.mass[free][:, free], count,
                                 infra.ordering_key[free])


def _finite(v):
    """JSON-safe: a non-finite float becomes None."""
    return None if isinstance(v, float) and not np.isfinite(v) else v


def _min(x: np.ndarray | None) -> float | None:
    """Minimum of a field that may be absent (quasi-static fields of campaign solves)."""
    return None if x is None else float(x.min())
