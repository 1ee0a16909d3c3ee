"""2D vehicle model (TTB-2D §3): rigid body + 2 bogies, wheels bonded to the rail.

Independent DOFs q = [y_c, y_B1, y_B2, theta_c, theta_B1, theta_B2] (m, rad; absolute, positive up,
pitch positive front-up). The wheelset masses are not in the vehicle matrices; they go to the rail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from ttbsense.catalog.vehicles import VehicleSpec, get_vehicle

GRAVITY_M_S2 = -9.81
N_DOF = 6


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """6x6 vehicle matrices (wheels held at zero) and the wheel map.

    K_v = ks a1 a1ᵀ + ks a2 a2ᵀ + Σ kp b_i b_iᵀ (C_v likewise), with a1 = e_yc + d_F e_θc − e_yB1,
    a2 = e_yc − d_B e_θc − e_yB2, b_i = rows of ``wheel_map``.
    """

    spec: VehicleSpec
    mass: np.ndarray  # (6,6) M_v [kg, kg m²]
    damping: np.ndarray  # (6,6) C_v
    stiffness: np.ndarray  # (6,6) K_v
    wheel_map: np.ndarray  # (4,6): b_i·q = vertical position of the primary-spring top above wheel i
    gravity_load_N: np.ndarray  # (6,) f_v = M_v [g, g, g, 0, 0, 0]

    @property
    def primary_stiffness_N_m(self) -> np.ndarray:
        """(4,) k_p per wheel [N/m]."""
        return np.full(4, self.spec.primary_stiffness_N_m)

    @property
    def primary_damping_Ns_m(self) -> np.ndarray:
        """(4,) c_p per wheel [N s/m]."""
        return np.full(4, self.spec.primary_damping_Ns_m)

    @property
    def wheelset_mass_kg(self) -> np.ndarray:
        """(4,) m_w per wheel [kg]."""
        return np.full(4, self.spec.wheelset_mass_kg)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def vehicle_model(spec: VehicleSpec | str) -> VehicleModel:
    """Build M_v, C_v, K_v (§3.3); b_F = b_R = bogie_wheelbase/2 for both bogies (Q-bogie)."""
    s = get_vehicle(spec)
    b = s.bogie_wheelbase_m / 2
    # rows: a1, a2 (secondary, front/rear), then b1..b4 (primary, wheels 1..4 front to rear)
    a = np.zeros((2, N_DOF))
    a[0, [0, 1, 3]] = 1.0, -1.0, s.front_bogie_arm_m
    a[1, [0, 2, 3]] = 1.0, -1.0, -s.rear_bogie_arm_m
    w = np.zeros((4, N_DOF))
    w[[0, 1, 2, 3], [1, 1, 2, 2]] = 1.0
    w[[0, 1, 2, 3], [4, 4, 5, 5]] = b, -b, b, -b

    def assemble(secondary, primary):
        return secondary * a.T @ a + primary * w.T @ w

    mass = np.diag([s.body_mass_kg, s.bogie_mass_kg, s.bogie_mass_kg, s.body_pitch_inertia_kg_m2,
                    s.bogie_pitch_inertia_kg_m2, s.bogie_pitch_inertia_kg_m2])
    return VehicleModel(
        spec=s, mass=_readonly(mass),
        damping=_readonly(assemble(s.secondary_damping_Ns_m, s.primary_damping_Ns_m)),
        stiffness=_readonly(assemble(s.secondary_stiffness_N_m, s.primary_stiffness_N_m)),
        wheel_map=_readonly(w),
        gravity_load_N=_readonly(mass @ np.array([GRAVITY_M_S2] * 3 + [0.0] * 3)))


def _model(model: VehicleModel | VehicleSpec | str) -> VehicleModel:
    return model if isinstance(model, VehicleModel) else vehicle_model(model)


def rigid_ground_state(model: VehicleModel | VehicleSpec | str) -> np.ndarray:
    """U0_v = K_v⁻¹ f_v with the wheels held at zero (6,) [m, rad]; sag is negative."""
    m = _model(model)
    return linalg.solve(m.stiffness, m.gravity_load_N, assume_a="sym")


def static_wheel_loads_N(model: VehicleModel | VehicleSpec | str) -> np.ndarray:
    """(4,) static wheel loads as positive compression [N]: −(k_p b_i·U0_v + m_w g)."""
    m = _model(model)
    return -(m.primary_stiffness_N_m * (m.wheel_map @ rigid_ground_state(m)) + m.wheelset_mass_kg * GRAVITY_M_S2)


def vehicle_frequencies_hz(model: VehicleModel | VehicleSpec | str) -> np.ndarray:
    """(6,) natural frequencies with the wheels fixed, sqrt(eig(K_v, M_v))/2π [Hz], ascending."""
    m = _model(model)
    lam = linalg.eigh(m.stiffness, m.mass, eigvals_only=True)
    return np.sort(np.sqrt(np.clip(lam, 0.0, None))) / (2 * np.pi)


__all__ = ["GRAVITY_M_S2", "VehicleModel", "vehicle_model", "rigid_ground_state", "static_wheel_loads_N",
           "vehicle_frequencies_hz"]
