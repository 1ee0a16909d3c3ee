"""Preset convoys (TTB-2D A01_Train, §3.8) and the convoy axle layout (§2)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ttbsense.catalog.vehicles import VehicleSpec, get_vehicle
from ttbsense.catalog.registry import Registry
from ttbsense.errors import require

_ICE = ("AVE_S103_C1", "AVE_S103_C2367", "AVE_S103_C2367", "AVE_S103_C45", "AVE_S103_C45",
        "AVE_S103_C2367", "AVE_S103_C2367", "AVE_S103_C8")

#: Preset convoys, leading vehicle first.
TRAINS = Registry("train.preset", {
    "Manchester_x1": ("Manchester_Benchmark",),
    "ICE3_8car": _ICE,
    "Eurostar_11": ("Eurostar_Locomotive", "Eurostar_EC1", *("Eurostar_EC2_EC8",) * 7,
                    "Eurostar_EC9", "Eurostar_Locomotive"),
    "ChineseStar_4": ("ChineseStar_PowerCar", *("DoubleDeck_Coach",) * 3),
    "Pioneer_M": ("Pioneer_M",),
    "Pioneer_R": ("Pioneer_R",),
    "Shinkansen_S300": ("Shinkansen_S300",),
},
    resolve=lambda names: tuple(get_vehicle(v) for v in names),
    what="a preset train name")

#: Where each preset convoy comes from (the vehicles' own sources are in VEHICLES).
TRAIN_SOURCES: dict[str, str] = {
    "Manchester_x1": "TTB-2D A01_Train default: one Manchester benchmark vehicle (Iwnicki 1998)",
    "ICE3_8car": "TTB-2D A01_Train preset: AVE S103 / ICE3 Velaro E, 8 cars C1, C2367 x2, C45 x2, "
                 "C2367 x2, C8 (Goicolea 2014)",
    "Eurostar_11": "TTB-2D A01_Train preset: Eurostar, locomotive, EC1, EC2_EC8 x7, EC9, locomotive; "
                   "articulated cars as coinciding axles (Domenech 2014)",
    "ChineseStar_4": "TTB-2D A01_Train preset: Chinese Star power car and 3 double-deck coaches "
                     "(Zhai, Wang & Cai 2009)",
    "Pioneer_M": "TTB-2D A01_Train preset: one Pioneer M vehicle (Antolin et al. 2013)",
    "Pioneer_R": "TTB-2D A01_Train preset: one Pioneer R vehicle (Antolin et al. 2013)",
    "Shinkansen_S300": "TTB-2D A01_Train preset: one Shinkansen 300 vehicle (Wu & Yang 2003)",
}


get_train = TRAINS.lookup


def axle_layout(vehicles: Iterable[VehicleSpec | str]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Convoy axle positions behind the train's leading axle [m] (vehicles coupled end to end).

    Returns (D (nveh,), [offsets of each vehicle's axles]) with D_1 = 0 and
    D_n = D_{n-1} + (Lb/2 + L + Le_R)_{n-1} + (Le_F - Lb/2)_n.
    """
    specs = [get_vehicle(v) for v in vehicles]
    require(len(specs) > 0, "train.vehicles", specs, "at least one vehicle")
    lead = [0.0]
    for prev, veh in zip(specs, specs[1:]):
        lead.append(lead[-1] + prev.lead_axle_to_rear_end_m + veh.front_end_to_lead_axle_m)
    lead = np.array(lead)
    return lead, [d + s.axle_offsets_m for d, s in zip(lead, specs)]


def train_length_m(vehicles: Iterable[VehicleSpec | str]) -> float:
    """TL: first to last axle [m]."""
    return float(max(o.max() for o in axle_layout(vehicles)[1]))


__all__ = ["TRAINS", "TRAIN_SOURCES", "get_train", "axle_layout", "train_length_m"]
