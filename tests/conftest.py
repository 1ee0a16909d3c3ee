"""Shared test material: the VBI-2D "Y-beam" of validation_oracles.md B.2 and its sprung vehicle,
and a track-less scenario of it (used by the oracle, convergence and limit-case tests).

Test modules import these names (``from conftest import L, beam_scenario``): pytest puts this
folder on ``sys.path``.
"""

from __future__ import annotations

import math

import pytest

from ttbsense.scenario import Scenario

G = 9.81
L, E, I, MU = 25.0, 3.5e10, 1.3901, 18358.0   # span m, Young's modulus Pa, second moment m⁴, kg/m
EI = E * I
M_V, K_V = 5750.0, 1595e3                     # sprung mass kg, its spring N/m
P = M_V * G                                   # static wheel load of the vehicle (wheel mass 0)
F1 = math.pi / (2 * L**2) * math.sqrt(EI / MU)  # first bending frequency [Hz]


def beam_scenario(*, speed=25.0, n_el=50, supports="simply_supported", zeta=0.0, after=0.0,
                  interaction=False, body=M_V, stiffness=K_V, damping=0.0, wheel=0.0, fmax=500.0,
                  dt=None, length=L, mu=MU, sections=None, irregularity=None,
                  solver_extra=None) -> Scenario:
    """Track-less beam (``n_el`` elements) crossed by one sprung mass; interaction=False makes it
    a moving force P. Records the midspan unless ``sections`` are given."""
    solver = {"interaction": interaction, "max_frequency_hz": fmax, "dt_s": dt, **(solver_extra or {})}
    data = {
        "train": {"sprung_mass": {"body_mass_kg": body, "stiffness_N_m": stiffness,
                                  "damping_Ns_m": damping, "wheel_mass_kg": wheel}, "speed_m_s": speed},
        "track": {"preset": "none"},
        "bridge": {"length_m": length, "supports": supports,
                   "overrides": {"youngs_modulus_Pa": E, "second_moment_m4": I, "mass_kg_m": mu,
                                 "damping_ratio": zeta}},
        "geometry": {"approach_length_m": 0, "after_length_m": after,
                     "bridge_element_length_m": length / n_el},
        "solver": solver,
        "output": {"sections_m": [length / 2] if sections is None else sections},
    }
    if irregularity is not None:
        data["irregularity"] = irregularity
    return Scenario.from_dict(data)


@pytest.fixture
def rng():
    """A seeded generator (no global random state in the tests either)."""
    import numpy as np

    return np.random.default_rng(20240607)
