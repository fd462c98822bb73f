"""Readers of SUMO's own XML outputs (the source of truth for every reported figure).

Collisions come from SUMO's collision check (``--collision-output``), counted as unique
unordered vehicle pairs; delays from tripinfo; crossings per junction from edgeData.
"""

from __future__ import annotations

import contextlib
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..model.network import JunctionModel

TRIPINFO_COLUMNS = {
    "depart": "depart_s",
    "arrival": "arrival_s",
    "duration": "duration_s",
    "routeLength": "route_length_m",
    "timeLoss": "sumo_time_loss_s",
    "waitingTime": "sumo_waiting_time_s",
    "stopTime": "stop_time_s",
    "departDelay": "depart_delay_s",
}


#: SUMO's emission device's totals per trip [mg] -> our columns [g].
EMISSION_COLUMNS = {"fuel_abs": "fuel_g", "CO2_abs": "co2_g", "NOx_abs": "nox_g"}


def read_tripinfo(path: Path) -> pd.DataFrame:
    """One row per vehicle that departed; ``arrived`` is False for unfinished trips.

    ``time_loss_s`` and ``waiting_time_s`` include the time held at stops (``stop_time_s``),
    which SUMO's own timeLoss and waitingTime leave out. Fuel, CO2 and NOx [g] come from the
    emission device (NaN without it), so far for unfinished trips.
    """
    rows = []
    for _, el in ET.iterparse(path):
        if el.tag == "tripinfo":
            row = {"vehicle_id": el.get("id")}
            row.update({col: float(el.get(attr, "nan")) for attr, col in TRIPINFO_COLUMNS.items()})
            # SUMO leaves scheduled stops out of timeLoss and waitingTime; a controller's
            # holds are stops, so they are added back: delay is delay, whoever imposed it
            row["time_loss_s"] = row["sumo_time_loss_s"] + row["stop_time_s"]
            row["waiting_time_s"] = row["sumo_waiting_time_s"] + row["stop_time_s"]
            row["arrived"] = row["arrival_s"] >= 0 and el.get("vaporized", "") == ""
            if not row["arrived"]:  # SUMO writes -1 for unfinished trips
                row["arrival_s"] = row["duration_s"] = math.nan
            emitted = el.find("emissions")
            for attr, col in EMISSION_COLUMNS.items():
                mg = float(emitted.get(attr, "nan")) if emitted is not None else math.nan
                row[col] = mg / 1000.0
            rows.append(row)
            el.clear()
    columns = [
        "vehicle_id",
        *TRIPINFO_COLUMNS.values(),
        "time_loss_s",
        "waiting_time_s",
        "arrived",
        *EMISSION_COLUMNS.values(),
    ]
    return pd.DataFrame(rows, columns=columns)


@dataclass(frozen=True)
class Collision:
    time_s: float
    kind: str  # SUMO's type: collision, frontal, junction, ...
    lane: str
    collider: str
    victim: str

    @property
    def pair(self) -> tuple[str, str]:
        return tuple(sorted((self.collider, self.victim)))  # type: ignore[return-value]


def read_collisions(path: Path) -> list[Collision]:
    if not path.exists():
        return []
    return [
        Collision(
            float(el.get("time", "nan")),
            el.get("type", ""),
            el.get("lane", ""),
            el.get("collider", ""),
            el.get("victim", ""),
        )
        for el in ET.parse(path).getroot().iter("collision")
    ]


def unique_pairs(collisions: list[Collision]) -> list[Collision]:
    """First record of each unordered colliding pair (SUMO may report a pair repeatedly)."""
    seen: dict[tuple[str, str], Collision] = {}
    for c in sorted(collisions, key=lambda c: c.time_s):
        seen.setdefault(c.pair, c)
    return list(seen.values())


def read_edge_entered(path: Path) -> dict[str, int]:
    """Vehicles that entered each edge over the whole run (edgeData ``entered``)."""
    entered: dict[str, int] = {}
    if not path.exists():
        return entered
    for el in ET.parse(path).getroot().iter("edge"):
        entered[el.get("id", "")] = entered.get(el.get("id", ""), 0) + int(
            float(el.get("entered", 0))
        )
    return entered


def read_edge_data(path: Path) -> pd.DataFrame:
    """SUMO's per-edge measures over the whole run (edgeData: ``timeLoss``, ``waitingTime``,
    ``density``, ``speed``, ``entered`` ...), one row per edge that saw traffic, indexed by
    edge id; empty without the file."""
    interval = ET.parse(path).getroot().find("interval") if path.exists() else None
    if interval is None:
        return pd.DataFrame()
    rows = {}
    for el in interval.iter("edge"):
        row = rows[el.get("id", "")] = {}
        for key, value in el.attrib.items():
            if key != "id":
                with contextlib.suppress(ValueError):
                    row[key] = float(value)
    return pd.DataFrame.from_dict(rows, orient="index")


def read_teleports(statistics_path: Path) -> int:
    el = ET.parse(statistics_path).getroot().find("teleports")
    return int(el.get("total", 0)) if el is not None else 0


def junction_crossings(
    junctions: dict[str, JunctionModel], entered: dict[str, int]
) -> dict[str, int]:
    """Vehicles that crossed each junction: entries into its outgoing edges (only reachable
    through the junction; insertions count as departures, not entries)."""
    return {jid: sum(entered.get(e, 0) for e in j.outgoing_edges) for jid, j in junctions.items()}
