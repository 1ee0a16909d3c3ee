import numpy as np
import pytest

from ttbsense.catalog import VEHICLES, get_vehicle
from ttbsense.vehicle import (GRAVITY_M_S2, rigid_ground_state, static_wheel_loads_N, vehicle_frequencies_hz,
                              vehicle_model)

# §3.7 derived values: total mass [kg], P_i [kN] w1..w4, y_c of U0 [m], f [Hz], wheelbase [m], length [m]
DERIVED = {
    "AVE_S103_C1": (62000, ["152.055"] * 4, "-0.39094", "0.804 1.090 6.317 6.323 10.525 10.525", 19.875, 25.835),
    "AVE_S103_C2367": (62000, ["152.055"] * 4, "-0.39094", "0.804 1.090 6.317 6.323 10.525 10.525", 19.875, 24.775),
    "AVE_S103_C8": (62000, ["152.055"] * 4, "-0.39094", "0.804 1.090 6.317 6.323 10.525 10.525", 19.875, 25.835),
    "AVE_S103_C45": (55400, ["135.869"] * 4, "-0.33795", "0.865 1.173 6.318 6.326 11.767 11.767", 19.875, 24.775),
    "ChineseStar_PowerCar": (77999.8, ["191.295"] * 4, "-0.20045", "1.127 1.198 7.169 7.171 7.594 7.594",
                             14.46, 17.46),
    "DoubleDeck_Coach": (40600, ["99.572"] * 4, "-0.22341", "1.064 1.126 8.033 8.035 8.656 8.656", 20.4, 23.4),
    "Eurostar_EC1": (47060, ["152.117", "152.117", "78.712", "78.712"], "-2.33861",
                     "0.311 0.553 7.804 7.805 12.489 12.489", 21.7, 26.3),
    "Eurostar_EC2_EC8": (35925, ["90.611", "90.611", "85.601", "85.601"], "-0.22567",
                         "1.063 1.658 6.338 6.359 9.534 9.534", 21.7, 18.7),
    "Eurostar_EC9": (40522, ["127.139", "127.139", "71.621", "71.621"], "-0.69475",
                     "0.574 1.020 5.027 5.034 7.746 7.746", 21.7, 25.23),
    "Eurostar_Locomotive": (62700, ["153.772"] * 4, "-0.13022", "1.395 2.143 9.933 10.026 12.489 12.489",
                            17.0, 26.55),
    "Manchester_Benchmark": (44482, ["109.092"] * 4, "-0.22056", "1.0725 1.2973 7.4187 7.4255 11.6174 11.6174",
                             21.56, 25.0),
    "Pioneer_M": (58000, ["142.245"] * 4, "-0.63595", "0.632 1.129 3.381 3.381 4.308 4.329", 20.5, 36.0),
    "Pioneer_R": (55000, ["134.887"] * 4, "-0.78270", "0.567 0.646 5.114 5.117 5.709 5.709", 20.5, 36.0),
    "Shinkansen_S300": (54950, ["134.765"] * 4, "-0.48579", "0.723 0.895 4.875 4.875 4.919 4.926", 20.0, 25.0),
}


def close_to_printed(value, printed: str):
    """|value - printed| within half a unit of the last printed digit (plus a hair for half-way cases)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    assert abs(value - float(printed)) <= 0.51 * 10.0**-decimals, (value, printed)


def test_table_covers_all_vehicles():
    assert set(DERIVED) == set(VEHICLES)


@pytest.mark.parametrize("name", sorted(DERIVED))
def test_derived_values(name):
    mass, loads_kn, yc, freqs, wheelbase, length = DERIVED[name]
    spec = get_vehicle(name)
    model = vehicle_model(spec)
    assert spec.total_mass_kg == pytest.approx(mass, rel=1e-12)
    loads = static_wheel_loads_N(model)
    for got, want in zip(loads, loads_kn):
        close_to_printed(-got / 1e3, "-" + want)  # table prints TTB's negative compression
    assert loads.sum() == pytest.approx(-spec.total_mass_kg * GRAVITY_M_S2, rel=1e-10)
    close_to_printed(rigid_ground_state(model)[0], yc)
    f = vehicle_frequencies_hz(model)
    assert f.shape == (6,) and np.all(np.diff(f) >= 0)
    for got, want in zip(f, freqs.split()):
        close_to_printed(got, want)
    assert spec.axle_offsets_m[-1] == pytest.approx(wheelbase, abs=1e-9)
    assert spec.length_m == pytest.approx(length, abs=1e-9)


def test_manchester_exact():
    model = vehicle_model("Manchester_Benchmark")
    np.testing.assert_allclose(static_wheel_loads_N(model), 109092.105, rtol=1e-8)
    np.testing.assert_allclose(vehicle_frequencies_hz(model),
                               [1.0724733, 1.2973333, 7.4186999, 7.4255424, 11.6173625, 11.6173625], rtol=1e-6)
    np.testing.assert_allclose(rigid_ground_state(model)[0], -0.22056, atol=5e-6)


def test_matrix_structure():
    spec = get_vehicle("Eurostar_EC1")
    m = vehicle_model(spec)
    for a in (m.mass, m.damping, m.stiffness):
        assert a.shape == (6, 6)
        np.testing.assert_array_equal(a, a.T)
    ks, kp, dF, dB, b = 9e4, 2.6e6, 5.448, 13.252, 1.5
    K = m.stiffness
    assert K[0, 0] == pytest.approx(2 * ks) and K[0, 1] == -ks and K[0, 2] == -ks
    assert K[0, 3] == pytest.approx(ks * dF - ks * dB) and K[3, 3] == pytest.approx(ks * (dF**2 + dB**2))
    assert K[1, 1] == pytest.approx(2 * kp + ks) and K[1, 3] == pytest.approx(-ks * dF)
    assert K[2, 3] == pytest.approx(ks * dB) and K[4, 4] == pytest.approx(2 * kp * b**2)
    assert K[1, 4] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_array_equal(m.wheel_map, [[0, 1, 0, 0, b, 0], [0, 1, 0, 0, -b, 0],
                                                [0, 0, 1, 0, 0, b], [0, 0, 1, 0, 0, -b]])
    np.testing.assert_allclose(np.diag(m.mass), [35860, 2200, 2200, 1.658e6, 1900, 1900])
    np.testing.assert_allclose(m.gravity_load_N, [35860 * -9.81, 2200 * -9.81, 2200 * -9.81, 0, 0, 0])
    assert m.damping[0, 0] == pytest.approx(2 * 2e4)
    assert m.primary_stiffness_N_m.tolist() == [kp] * 4 and m.wheelset_mass_kg.tolist() == [1700] * 4
    assert m.primary_damping_Ns_m.tolist() == [1.2e4] * 4
    with pytest.raises(ValueError):
        m.stiffness[0, 0] = 1.0  # read-only
