"""One row per junction of a run (``junctions.parquet``), for city-scale what-ifs: how each
junction was handled and what happened there."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..control.deadlock import DeadlockEvent
from ..control.events import ControllerEvents
from ..model.network import NetworkModel, internal_lane_junction
from ..sumo.geometry import NetworkGeometry
from ..sumo.outputs import Collision
from .ssm import serious

#: A serious conflict belongs to the junction whose node is nearest its extreme point, if
#: that node is this close [m]: the box and the queue at its stop lines.
CONFLICT_JUNCTION_RADIUS_M = 25.0

COLUMNS = [
    "junction",
    "node_type",
    "control",
    "crossings",
    "throughput_veh_h",
    "collisions",
    "conflicts",
    "deadlocks",
    "auctions",
    "gridlocks",
    "mean_wait_s",
]


def junction_table(
    network: NetworkModel,
    strategy: str,
    crossings: dict[str, int],
    sim_hours: float,
    collisions: Sequence[Collision],
    deadlocks: Sequence[DeadlockEvent],
    events: ControllerEvents | None,
    conflicts: dict[str, int] | None = None,
) -> pd.DataFrame:
    """The observed junctions (under control unless the strategy is SUMO's own rules) and the
    ones left to SUMO with the reason. ``collisions``: on the junction's internal lanes, from
    SUMO's collision check; ``conflicts``: serious SSM conflicts placed at the junction (see
    :func:`conflicts_at_junctions`; NaN without SSM); ``mean_wait_s``: from becoming an active
    agent to going, for controlled runs [s]; ``gridlocks``: waits-for cycles the controller
    dissolved whose lanes lead to the junction."""
    near = conflicts if conflicts is not None else {}
    no_ssm = np.nan if conflicts is None else 0
    on_junction: dict[str, int] = {}
    for c in collisions:
        jid = internal_lane_junction(c.lane)
        if jid is not None:
            on_junction[jid] = on_junction.get(jid, 0) + 1
    locks: dict[str, int] = {}
    for e in deadlocks:
        locks[e.junction] = locks.get(e.junction, 0) + 1
    auctions: dict[str, int] = {}
    waits: dict[str, list[float]] = {}
    gridlocks: dict[str, int] = {}
    if events is not None:
        for g in events.gridlocks:
            for jid in g.junctions:
                gridlocks[jid] = gridlocks.get(jid, 0) + 1
        for a in events.auctions:
            auctions[a.junction] = auctions.get(a.junction, 0) + 1
        for entry in events.entries:
            if entry.how != "unheld":
                waits.setdefault(entry.junction, []).append(entry.go_s - entry.active_s)
    how = f"controlled: {strategy}" if events is not None else "observed: SUMO's own rules"
    rows = [
        {
            "junction": jid,
            "node_type": j.node_type,
            "control": how,
            "crossings": crossings.get(jid, 0),
            "throughput_veh_h": round(crossings.get(jid, 0) / sim_hours, 4),
            "collisions": on_junction.get(jid, 0),
            "conflicts": near.get(jid, no_ssm),
            "deadlocks": locks.get(jid, 0),
            "auctions": auctions.get(jid, 0) if events is not None else np.nan,
            "gridlocks": gridlocks.get(jid, 0) if events is not None else np.nan,
            "mean_wait_s": round(float(np.mean(waits[jid])), 3) if waits.get(jid) else np.nan,
        }
        for jid, j in sorted(network.junctions.items())
    ]
    rows += [
        {
            "junction": jid,
            "node_type": "",
            "control": f"left to SUMO: {why}",
            "crossings": np.nan,
            "throughput_veh_h": np.nan,
            "collisions": on_junction.get(jid, 0),
            "conflicts": near.get(jid, no_ssm),
            "deadlocks": np.nan,
            "auctions": np.nan,
            "gridlocks": np.nan,
            "mean_wait_s": np.nan,
        }
        for jid, why in sorted(network.skipped_junctions.items())
    ]
    return pd.DataFrame(rows, columns=COLUMNS)


def conflicts_at_junctions(conflicts: pd.DataFrame, geometry: NetworkGeometry) -> dict[str, int]:
    """Junction id -> serious SSM conflicts (TTC < 1.5 s or PET < 1 s) whose extreme point
    (SUMO's position of the minimum TTC, else of the PET) lies within
    ``CONFLICT_JUNCTION_RADIUS_M`` of the junction's node."""
    found = conflicts[serious(conflicts)].dropna(subset=["x_m", "y_m"])
    where = geometry.nearest_junction(
        found["x_m"].to_numpy(), found["y_m"].to_numpy(), CONFLICT_JUNCTION_RADIUS_M
    )
    out: dict[str, int] = {}
    for jid in where:
        if jid is not None:
            out[jid] = out.get(jid, 0) + 1
    return out


def collisions_at_observed(table: pd.DataFrame) -> int:
    """Collisions (SUMO's check) on the junctions of a run's :func:`junction_table` that are
    under control, or, under SUMO's own rules, would be (the same junctions, observed)."""
    observed = table["control"].astype(str).str.startswith(("controlled", "observed"))
    return int(table.loc[observed, "collisions"].sum())
