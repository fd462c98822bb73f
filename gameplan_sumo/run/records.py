"""Per-auction records for evaluation: the controller's decisions joined with ground truth.

The controller logs what it decided (agents, bids, order, payments). Only here, after the
run, are the hidden valuations joined in to compute utilities and welfare, and outcomes
attributed to the auction in force at the junction when they happened: defections
(the drivers' log), collisions on the junction's internal lanes (SUMO's collision output)
and deadlocks (the detector).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..control.deadlock import DeadlockEvent
from ..control.events import ControllerEvents, JunctionEntry
from ..drivers.reactions import Defection
from ..model.network import internal_lane_junction
from ..sumo.outputs import Collision
from .summary import ControlFigures

COLUMNS = [
    "auction_id",
    "junction",
    "time_s",
    "strategy",
    "concurrent",
    "agents",
    "order",
    "bids",
    "slot_quality",
    "payments",
    "valuations",
    "utilities",
    "welfare",
    "welfare_optimal",
    "welfare_efficiency",
    "released",
    "forced_releases",
    "defections",
    "collisions",
    "deadlocks",
]


def _in_force(auctions: pd.DataFrame, junction: str, time_s: float) -> int | None:
    """The auction at ``junction`` in force at ``time_s`` (the latest one held by then)."""
    rows = auctions[(auctions["junction"] == junction) & (auctions["time_s"] <= time_s)]
    return int(rows["auction_id"].iloc[-1]) if len(rows) else None


def auction_records(
    events: ControllerEvents,
    defections: Sequence[Defection],
    controlled: Sequence[str],
    truth: pd.DataFrame,
    collisions: Sequence[Collision],
    deadlocks: Sequence[DeadlockEvent],
) -> pd.DataFrame:
    """One row per auction (see COLUMNS); list-valued columns are aligned with ``order``.
    ``controlled``: the junctions under control (outcomes elsewhere are not attributed)."""
    # vars(): the events' own field dicts (asdict's deep copy cost a second per 10,000 auctions)
    log = pd.DataFrame([vars(a) for a in events.auctions])
    if log.empty:
        return pd.DataFrame(columns=COLUMNS)
    for column in ("order", "bids", "slot_quality", "payments", "released_before"):
        log[column] = log[column].map(list)
    log = log.sort_values(["time_s", "auction_id"], kind="stable").reset_index(drop=True)
    valuation = dict(zip(truth["vehicle_id"], truth["valuation"], strict=True))
    vals, utils, welfare, best = [], [], [], []
    for order, alpha, pay in zip(log["order"], log["slot_quality"], log["payments"], strict=True):
        v = np.array([valuation.get(a, math.nan) for a in order], dtype=float)
        a = np.asarray(alpha)
        vals.append(v.tolist())
        utils.append((v * a - np.asarray(pay)).tolist())
        welfare.append(float(v @ a))
        best.append(float(np.sort(v)[::-1] @ a))  # the order by true valuation
    log["agents"] = log["order"].apply(sorted)
    log["valuations"], log["utilities"], log["welfare"] = vals, utils, welfare
    log["welfare_optimal"] = best
    log["welfare_efficiency"] = np.where(
        np.asarray(best) > 0, np.asarray(welfare) / np.asarray(best), 1.0
    )

    released: dict[int, list[str]] = {}
    forced: dict[int, int] = {}
    for r in events.releases:
        released.setdefault(r.auction_id, []).append(r.vehicle)
        forced[r.auction_id] = forced.get(r.auction_id, 0) + int(r.forced)
    log["released"] = log["auction_id"].map(lambda a: released.get(a, []))
    log["forced_releases"] = log["auction_id"].map(lambda a: forced.get(a, 0))

    def count(events: list[tuple[str, float]]) -> dict[int, int]:
        out: dict[int, int] = {}
        for junction, t in events:
            a = _in_force(log, junction, t)
            if a is not None:
                out[a] = out.get(a, 0) + 1
        return out

    went = count([(d.junction, d.time_s) for d in defections])
    on_junction = [(internal_lane_junction(c.lane), c.time_s) for c in collisions]
    crashes = count([(j, t) for j, t in on_junction if j in controlled])
    locks = count([(e.junction, e.start_s) for e in deadlocks if e.junction in controlled])
    for name, counts in (("defections", went), ("collisions", crashes), ("deadlocks", locks)):
        log[name] = log["auction_id"].map(lambda a, c=counts: c.get(a, 0)).astype(int)
    return log[COLUMNS]


def time_welfare(
    entries: Sequence[JunctionEntry], valuations: dict[str, float], turn_time_s: float = 1.0
) -> float | None:
    """Mean over vehicles of v_i / t_i, the paper's time reward weighted by the hidden
    valuation: t_i is the time from becoming an active agent until entering the junction,
    plus ``turn_time_s``. The same vehicles for the same seed whatever the strategy, so it
    compares strategies on the same runs (per-auction welfare does not: auctions differ).
    Vehicles without a driver (no valuation: a bus, a truck) are left out."""
    values = [
        valuations[e.vehicle] / (e.go_s - e.active_s + turn_time_s)
        for e in entries
        if e.vehicle in valuations and e.how != "unheld" and not math.isnan(valuations[e.vehicle])
    ]
    return round(float(np.mean(values)), 6) if values else None


def control_figures(
    auctions: pd.DataFrame,
    events: ControllerEvents,
    defections: int,
    refused_commands: int,
    collisions: int,
    valuations: dict[str, float],
) -> ControlFigures:
    """Run-level figures of a controlled run (``auctions``: the table of :func:`auction_records`)."""
    n = len(auctions)
    contested = auctions[auctions["order"].apply(len) >= 2] if n else auctions
    return ControlFigures(
        auctions=n,
        defections=defections,
        forced_releases=int(auctions["forced_releases"].sum()) if n else 0,
        refused_commands=refused_commands,
        mean_welfare=round(float(auctions["welfare"].mean()), 6) if n else None,
        time_welfare=time_welfare(events.entries, valuations),
        contested_auctions=len(contested),
        welfare_efficiency=round(float(contested["welfare_efficiency"].mean()), 6)
        if len(contested)
        else None,
        collisions_per_100_auctions=round(100.0 * collisions / n, 4) if n else None,
        gridlock_cycles=len(events.gridlocks),
    )
