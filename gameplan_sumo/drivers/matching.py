"""The matched-compliance SUMO baseline's targets: how often drivers break SUMO's rules.

Under control a complier's junction risk (jmIgnoreFoeProb, jmIgnoreJunctionFoeProb,
impatience) is zeroed and only a held driver who defects drives with it again; under SUMO's
own rules every driver keeps it. The matched baseline (``strategy: sumo`` with
``drivers.sumo_rule_breaking``) removes that difference: each driver of class c breaks
SUMO's rules (keeps its junction risk for its trip) with probability r_c, every other
driver's is zeroed, as a complier's is under control.

The match is per class and per vehicle: r_c = (distinct drivers of class c who defected at
least once under control) / (drivers of class c who departed), pooled over a controlled
study's calibration seeds and strategies, so that both arms have the same expected number
of risk-taking drivers of each class. (On a one-junction network a trip is one junction
crossing; on a network where a trip crosses several controlled junctions a rule breaker
keeps its risk at all of them, while a defector takes it up only where it defected.)
"""

from __future__ import annotations

from collections.abc import Iterable

import pandas as pd

from .settings import DRIVER_CLASSES


def matched_rates(vehicles: pd.DataFrame, defectors: Iterable[str]) -> dict[str, float]:
    """Class -> share of its departed drivers who defected at least once.

    ``vehicles``: ground truth per vehicle (``vehicle_id``, ``driver_class``, ``departed``),
    one or more runs stacked (``run`` column: vehicle ids are per run); ``defectors``: the
    vehicles that defected, as ``vehicle_id`` or ``run/vehicle_id`` when stacked. A class
    with no departed driver is left out."""
    v = vehicles[vehicles["departed"].astype(bool) & vehicles["driver_class"].notna()]
    ids = v["vehicle_id"].astype(str)
    if "run" in v:
        ids = v["run"].astype(str) + "/" + ids
    broke = ids.isin(set(defectors))
    out = {}
    for cls in DRIVER_CLASSES:
        mine = (v["driver_class"] == cls).to_numpy()
        if mine.any():
            out[cls] = round(float(broke[mine].mean()), 6)
    return out
