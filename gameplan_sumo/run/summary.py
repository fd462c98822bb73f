"""The typed summary of one run, built in one place (:func:`summarise`) from SUMO's outputs,
the deadlock detector and, for controlled runs, the controller's and drivers' records.

``summary.json`` is :meth:`RunSummary.to_dict`: one flat mapping, the keys of every section
side by side (a sweep's ``runs.parquet`` has one column per key).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..control.deadlock import DeadlockEvent
from ..service.outage import ReportsOutage, ServiceOutage
from ..sumo.outputs import Collision


def per_1000(count: int, vehicles: int) -> float:
    return round(1000.0 * count / vehicles, 4) if vehicles else math.nan


def _mean(values: pd.Series) -> float | None:
    values = values.dropna()
    return round(float(values.mean()), 4) if len(values) else None


def _p95(values: pd.Series) -> float | None:
    values = values.dropna()
    return round(float(np.percentile(values, 95)), 4) if len(values) else None


def _total(trips: pd.DataFrame, column: str, scale: float) -> float | None:
    """Sum of ``column`` over the trips, times ``scale`` (None without the column or data)."""
    if column not in trips or not trips[column].notna().any():
        return None
    return round(float(trips[column].sum()) * scale, 4)


def total_delay_veh_h(vehicles: pd.DataFrame, sim_end_s: float) -> float:
    """Delay of every planned vehicle, summed [veh h]: a vehicle that got in counts its
    time loss (time held at stops included; for one still en route at the end, its loss so
    far, from SUMO's unfinished tripinfo) plus its departure delay (insertion later than
    planned); one that never got in counts the time from its planned departure to the end
    of the run. Vehicles of extra route files (``sumo.options``) count only once inserted."""
    departed = vehicles["depart_s"].notna()
    got_in = vehicles[departed]
    inserted_s = (
        got_in["time_loss_s"].fillna(0.0).sum() + got_in["depart_delay_s"].fillna(0.0).sum()
    )
    planned = vehicles.loc[~departed, "planned_depart_s"].dropna()
    never_in_s = (sim_end_s - planned).clip(lower=0.0).sum()
    return round(float(inserted_s + never_in_s) / 3600.0, 4)


@dataclass(frozen=True)
class TripFigures:
    """Delay over finished trips [s] (time held at a controller's stop included), and the
    total delay over every planned vehicle (:func:`total_delay_veh_h`), which a run whose
    vehicles stay stuck or never get in cannot make look small. Stops (``run/stops.py``),
    fuel, CO2 and NOx (SUMO's emission device): means per finished trip [g], and totals
    over every vehicle that got in, so far for those still en route [kg, NOx g]."""

    mean_time_loss_s: float | None
    p95_time_loss_s: float | None
    mean_waiting_time_s: float | None
    p95_waiting_time_s: float | None
    mean_time_to_goal_s: float | None
    mean_depart_delay_s: float | None
    total_delay_veh_h: float | None = None
    mean_stops: float | None = None
    mean_fuel_g: float | None = None
    mean_co2_g: float | None = None
    mean_nox_g: float | None = None
    fuel_total_kg: float | None = None
    co2_total_kg: float | None = None
    nox_total_g: float | None = None

    @classmethod
    def from_trips(
        cls, trips: pd.DataFrame, vehicles: pd.DataFrame | None = None, sim_end_s: float = 0.0
    ) -> TripFigures:
        """Figures of ``trips`` (tripinfo); with ``vehicles`` (every planned vehicle merged
        with its trip) and the run's end [s], the total delay too."""
        done = trips[trips["arrived"]]
        stops = None
        if vehicles is not None and "stops" in vehicles:
            stops = _mean(vehicles.loc[vehicles["arrived"], "stops"])
        return cls(
            mean_time_loss_s=_mean(done["time_loss_s"]),
            p95_time_loss_s=_p95(done["time_loss_s"]),
            mean_waiting_time_s=_mean(done["waiting_time_s"]),
            p95_waiting_time_s=_p95(done["waiting_time_s"]),
            mean_time_to_goal_s=_mean(done["duration_s"]),
            mean_depart_delay_s=_mean(trips["depart_delay_s"]),
            total_delay_veh_h=None if vehicles is None else total_delay_veh_h(vehicles, sim_end_s),
            mean_stops=stops,
            mean_fuel_g=_mean(done["fuel_g"]) if "fuel_g" in done else None,
            mean_co2_g=_mean(done["co2_g"]) if "co2_g" in done else None,
            mean_nox_g=_mean(done["nox_g"]) if "nox_g" in done else None,
            fuel_total_kg=_total(trips, "fuel_g", 1e-3),
            co2_total_kg=_total(trips, "co2_g", 1e-3),
            nox_total_g=_total(trips, "nox_g", 1.0),
        )


@dataclass(frozen=True)
class EpisodeFigures:
    """Per-episode rates, as the paper reports them (share of episodes)."""

    episodes: int
    episodes_with_collision: int
    episodes_with_deadlock: int
    episode_collision_rate: float | None
    episode_deadlock_rate: float | None
    #: Every vehicle of the episode arrived, with no collision and no deadlock.
    episode_success_rate: float | None

    @classmethod
    def from_run(
        cls, vehicles: pd.DataFrame, pairs: list[Collision], deadlocks: list[DeadlockEvent]
    ) -> EpisodeFigures:
        episode_of = dict(zip(vehicles["vehicle_id"], vehicles["episode"], strict=True))
        n = int(vehicles["episode"].max()) + 1 if len(vehicles) else 0
        collided = {episode_of[v] for c in pairs for v in c.pair if v in episode_of}
        deadlocked = {episode_of[v] for e in deadlocks for v in e.vehicles if v in episode_of}
        unfinished = set(vehicles.loc[~vehicles["arrived"], "episode"].dropna().astype(int))
        failed = collided | deadlocked | unfinished

        def rate(k: int) -> float | None:
            return round(k / n, 4) if n else None

        return cls(
            n,
            len(collided),
            len(deadlocked),
            rate(len(collided)),
            rate(len(deadlocked)),
            round(1 - len(failed) / n, 4) if n else None,
        )


@dataclass(frozen=True)
class ControlFigures:
    """What a turn-order controller did, and how well its orders served the hidden valuations."""

    auctions: int
    defections: int
    forced_releases: int
    refused_commands: int
    #: Mean over auctions of sum(v alpha); depends on auction sizes: not comparable across strategies.
    mean_welfare: float | None
    #: Mean over vehicles of v / (time from active to going + 1 s): comparable on common seeds.
    time_welfare: float | None
    #: Auctions with at least two agents.
    contested_auctions: int
    #: Welfare over the welfare of ordering by true valuation, mean over contested auctions.
    welfare_efficiency: float | None
    collisions_per_100_auctions: float | None
    #: Waits-for cycles across junctions the controller found and dissolved (gridlocks forming).
    gridlock_cycles: int = 0


@dataclass(frozen=True)
class SafetyFigures:
    """Surrogate safety from SUMO's SSM device (``run.ssm``): conflicting vehicle pairs."""

    #: Pairs SUMO logged (TTC < 3 s or PET < 2 s).
    ssm_conflicts_logged: int
    #: Pairs whose time to collision fell below 1.5 s.
    ttc_conflicts: int
    ttc_conflicts_per_1000_veh: float
    #: Pairs whose post-encroachment time was below 1 s.
    pet_conflicts: int
    pet_conflicts_per_1000_veh: float
    #: Minimum TTC over the logged pairs: smallest, 5th percentile, median [s].
    min_ttc_s: float | None
    min_ttc_p05_s: float | None
    min_ttc_median_s: float | None


@dataclass(frozen=True)
class RunSummary:
    """Everything ``summary.json`` says about one run. Durations [s], speeds [m/s]."""

    scenario: str
    network: str
    net_file: str
    junctions: list[str]
    strategy: str
    seed: int
    backend: str
    sumo_version: str
    gameplan_sumo_version: str
    sumo_options: dict[str, str]
    step_length_s: float
    duration_s: float
    sim_end_s: float
    demand_mode: str
    aggressive_share: float
    aggressive_count: int | None
    speed_limit_m_s: float | None
    vehicles_planned: int
    vehicles_aggressive: int
    vehicles_departed: int
    vehicles_arrived: int
    #: Unique colliding pairs from SUMO's collision check.
    collisions: int
    collisions_junction: int
    collisions_per_1000_veh: float
    deadlocks: int
    deadlocks_unresolved: int
    deadlock_events: tuple[DeadlockEvent, ...]
    teleports: int
    throughput_veh_h: float
    throughput_per_junction_veh_h: dict[str, float]
    crossings_per_junction: dict[str, int]
    wall_s: float
    trips: TripFigures
    episodes: EpisodeFigures | None = None
    control: ControlFigures | None = None
    safety: SafetyFigures | None = None
    #: Hash of the resolved scenario, its network's content and the package version.
    scenario_digest: str = ""
    #: Deadlocks whose agents waited for room behind the junction (spillback), and those
    #: that were part of a waits-for cycle of deadlocked junctions (gridlock).
    deadlocks_spillback: int = 0
    deadlocks_in_cycles: int = 0
    #: Collisions on the junctions under control (under SUMO's own rules: on the junctions
    #: a controller would take, observed), from SUMO's collision check.
    collisions_controlled: int = 0
    #: Outages of the decision service (``run --decision-service`` only).
    service: ServiceOutage | None = None
    #: Where it ran (OS, C library, CPU, Python: ``run/platform_id.py``).
    platform: str = ""
    #: Which code made it: the digest of the package's source (``identity.code_digest``).
    code_digest: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The flat mapping written to ``summary.json``."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in ("trips", "episodes", "control", "safety", "service"):
                if value is not None:
                    out.update(dataclasses.asdict(value))
            elif f.name == "deadlock_events":
                out[f.name] = [
                    {
                        "junction": e.junction,
                        "start_s": e.start_s,
                        "detected_s": e.detected_s,
                        "end_s": e.end_s,
                        "vehicles": list(e.vehicles),
                        "waits_for": list(e.waits_for),
                        "in_cycle": e.in_cycle,
                    }
                    for e in value
                ]
            else:
                out[f.name] = value
        return out


def service_section(controller: object) -> ServiceOutage | None:
    """The decision-service record of a run that asked one (None for any other)."""
    return controller.outage() if isinstance(controller, ReportsOutage) else None
