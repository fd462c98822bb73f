"""Settings of the simulated humans: demand, driver mix, defection model (the scenario's
``demand:``, ``drivers:`` and ``incentive:`` sections)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class DemandConfig:
    """Traffic demand. ``flow``: Poisson arrivals per approach for ``duration_s``.
    ``episode``: ``episode_vehicles`` vehicles that reach the junction at about the same time."""

    mode: Literal["flow", "episode"] = "flow"
    #: Arrival rate per approach [veh/h]; a number for every approach, or ``{edge_id: rate}``.
    veh_per_hour: float | dict[str, float] = 300.0
    #: Vehicles per episode (episode mode), spread round-robin over the approaches.
    episode_vehicles: int = 4
    #: Number of episodes in one run (episode mode), each ``episode_interval_s`` apart [s].
    episode_count: int = 1
    episode_interval_s: float = 60.0
    #: Spread of departure times within an episode [s].
    episode_jitter_s: float = 1.0


@dataclass(frozen=True)
class DriversConfig:
    """Simulated driver population (ground truth, never seen by a controller)."""

    #: Probability that a vehicle's driver is aggressive, in [0, 1].
    aggressive_share: float = 0.0
    #: Exact number of aggressive drivers (overrides the share): per episode in episode
    #: mode (the paper's "# aggressive agents"), among all vehicles of the run in flow mode.
    aggressive_count: int | None = None


@dataclass(frozen=True)
class IncentiveConfig:
    """Defection model of the simulated drivers (``compliance: incentive``), see ``gameplan_sumo/drivers/reactions.py``."""

    #: Rate at which an envious driver with valuation 1 breaks form when it has just stopped [1/s].
    base_rate_per_s: float = 0.05
    #: The rate grows by the base rate for every this-many seconds waited [s].
    wait_scale_s: float = 10.0
