"""Surrogate safety from SUMO's SSM device: the conflicts behind the collisions.

SUMO logs a conflict once per equipped vehicle of a pair (ego and foe swap), with its
minimum time to collision (TTC) and post-encroachment time (PET). Here a conflict is one
unordered vehicle pair and its encounter: the smallest TTC and PET either side saw.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

from .summary import SafetyFigures, per_1000

#: Cut-offs of a serious conflict [s] (the usual ones in the surrogate safety literature).
TTC_CONFLICT_S = 1.5
PET_CONFLICT_S = 1.0
CONFLICT_COLUMNS = [
    "vehicle_a",
    "vehicle_b",
    "begin_s",
    "end_s",
    "min_ttc_s",
    "ttc_time_s",
    "pet_s",
    "x_m",
    "y_m",
]


def _value(el: ET.Element | None) -> float:
    text = el.get("value", "NA") if el is not None else "NA"
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_conflicts(path: Path) -> pd.DataFrame:
    """One row per conflicting pair (see CONFLICT_COLUMNS; NaN where SUMO had no value)."""
    pairs: dict[tuple[str, str], dict] = {}
    if path.is_file():
        for _, el in ET.iterparse(path):
            if el.tag != "conflict":
                continue
            a, b = sorted((el.get("ego", ""), el.get("foe", "")))
            ttc_el = el.find("minTTC")
            ttc, pet = _value(ttc_el), _value(el.find("PET"))
            row = pairs.setdefault(
                (a, b),
                {"vehicle_a": a, "vehicle_b": b, "begin_s": math.inf, "end_s": -math.inf},
            )
            row["begin_s"] = min(row["begin_s"], float(el.get("begin", "nan")))
            row["end_s"] = max(row["end_s"], float(el.get("end", "nan")))
            if not math.isnan(ttc) and ttc < row.get("min_ttc_s", math.inf):
                row["min_ttc_s"] = ttc
                row["ttc_time_s"] = _value_of(ttc_el, "time")
                row["x_m"], row["y_m"] = _position(ttc_el)
            if not math.isnan(pet):
                row["pet_s"] = min(pet, row.get("pet_s", math.inf))
                if "x_m" not in row:
                    row["x_m"], row["y_m"] = _position(el.find("PET"))
            el.clear()
    return pd.DataFrame(list(pairs.values()), columns=CONFLICT_COLUMNS).astype(
        {c: float for c in CONFLICT_COLUMNS[2:]}
    )


def _position(el: ET.Element | None) -> tuple[float, float]:
    """Where SUMO saw the conflict's extreme value (network coordinates [m]; NaN if not)."""
    try:
        x, y = (float(v) for v in el.get("position", "").split(",")[:2])  # type: ignore[union-attr]
    except (AttributeError, ValueError):
        return math.nan, math.nan
    return x, y


def serious(conflicts: pd.DataFrame) -> pd.Series:
    """Which conflicts are serious: TTC < 1.5 s or PET < 1 s."""
    return (conflicts["min_ttc_s"] < TTC_CONFLICT_S) | (conflicts["pet_s"] < PET_CONFLICT_S)


def _value_of(el: ET.Element | None, attr: str) -> float:
    try:
        return float(el.get(attr, "nan")) if el is not None else math.nan
    except ValueError:
        return math.nan


def safety_figures(conflicts: pd.DataFrame, vehicles_departed: int) -> SafetyFigures:
    """Serious conflicts (TTC < 1.5 s, PET < 1 s) per run and per 1000 vehicles, and the
    distribution of the minimum TTC over conflicting pairs [s]."""
    ttc = conflicts["min_ttc_s"].dropna().to_numpy()
    pet = conflicts["pet_s"].dropna().to_numpy()
    n_ttc = int((ttc < TTC_CONFLICT_S).sum())
    n_pet = int((pet < PET_CONFLICT_S).sum())

    def quantile(q: float) -> float | None:
        return round(float(np.quantile(ttc, q)), 4) if len(ttc) else None

    return SafetyFigures(
        ssm_conflicts_logged=len(conflicts),
        ttc_conflicts=n_ttc,
        ttc_conflicts_per_1000_veh=per_1000(n_ttc, vehicles_departed),
        pet_conflicts=n_pet,
        pet_conflicts_per_1000_veh=per_1000(n_pet, vehicles_departed),
        min_ttc_s=quantile(0.0),
        min_ttc_p05_s=quantile(0.05),
        min_ttc_median_s=quantile(0.5),
    )
