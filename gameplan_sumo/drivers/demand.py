"""Traffic demand: vehicles, their routes, departure times and (hidden) drivers.

``flow`` mode draws Poisson arrivals per approach; ``episode`` mode sends
``episode_vehicles`` vehicles spread over the approaches so they reach the junction at
about the same time, as in the paper's tables. Random numbers come from the scenario's
seed only (never from the strategy), so every strategy sees the same traffic for a seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..model.errors import ScenarioError
from ..model.network import NetworkModel
from ..model.seeds import SeedPlan
from .population import (
    Driver,
    deploy,
    draw_drivers,
    individualise,
    match_rule_breaking,
    redraw_junction_risk,
)
from .settings import DemandConfig, DriversConfig

if TYPE_CHECKING:
    import pandas as pd

#: SUMO's vehicle class of a vType that names none (and of SUMO's default type).
PASSENGER = "passenger"


@dataclass(frozen=True)
class UserVType:
    """A vType of the user's files as duarouter wrote it: its attributes but the id (SUMO
    strings: ``length``, ``vClass``, ``guiShape`` ...) and its inner XML (``<param>`` ...)."""

    id: str
    attributes: tuple[tuple[str, str], ...] = ()
    inner_xml: str = ""
    #: Known to SUMO without our routes file (an additional file's, or SUMO's default types).
    external: bool = False

    @property
    def vclass(self) -> str:
        return dict(self.attributes).get("vClass", PASSENGER)


@dataclass(frozen=True)
class GivenTrip:
    """A vehicle of a user's route file, already routed: id, departure [s], route edges, its
    own vType (None: SUMO's default car), and its other attributes (``depart``,
    ``departLane``, ``line`` ...) and inner XML (route, stops, params) as duarouter wrote them."""

    id: str
    depart_s: float
    route: tuple[str, ...]
    vtype: UserVType | None = None
    attributes: tuple[tuple[str, str], ...] = ()
    inner_xml: str = ""

    @property
    def vclass(self) -> str:
        return self.vtype.vclass if self.vtype else PASSENGER


@dataclass(frozen=True)
class PlannedVehicle:
    """A vehicle of the run. ``driver``: its simulated human (None for a user's vehicle of
    another class than passenger: a bus, a truck, a bicycle keep their own types)."""

    id: str
    depart_s: float
    approach: str
    destination: str
    route: tuple[str, ...]
    episode: int
    driver: Driver | None
    #: The user's vehicle it stands for (routes mode), else None (generated demand).
    given: GivenTrip | None = None

    @property
    def vclass(self) -> str:
        return self.given.vclass if self.given else PASSENGER


def approach_rates(demand: DemandConfig, net: NetworkModel) -> dict[str, float]:
    """Arrival rate per approach (source edge) [veh/h]; a mapping must name real approaches."""
    rates = demand.veh_per_hour
    if not isinstance(rates, dict):
        return {edge: float(rates) for edge in sorted(net.source_edges)}
    for edge in rates:
        if edge not in net.source_edges:
            raise ScenarioError(
                f"demand.veh_per_hour.{edge}: not an approach of this network "
                f"(approaches: {', '.join(sorted(net.source_edges))})"
            )
    return {edge: float(rates.get(edge, 0.0)) for edge in sorted(net.source_edges)}


def plan_vehicles(
    demand: DemandConfig,
    population: DriversConfig,
    duration_s: float,
    net: NetworkModel,
    seeds: SeedPlan,
    given: Sequence[GivenTrip] = (),
) -> list[PlannedVehicle]:
    """All vehicles of a run, sorted by departure time (flows for ``duration_s`` [s]); in
    ``routes`` mode the ``given`` trips of the user's files, each passenger vehicle with a
    driver drawn from the population (other classes keep their own types, without one)."""
    if demand.mode == "routes":
        return _given_vehicles(given, population, seeds)
    destinations = {src: sorted(net.routes_from(src)) for src in net.source_edges}
    approaches = sorted(src for src, dsts in destinations.items() if dsts)
    if not approaches:
        raise ScenarioError(
            f"network: no route from any source edge to any sink edge in {net.path.name}"
        )
    traffic_rng, driver_rng = seeds.rng("traffic"), seeds.rng("drivers")
    d = demand
    trips: list[tuple[float, str, int]] = []  # (depart, approach, episode)
    if d.mode == "flow":
        for edge, rate in approach_rates(demand, net).items():
            if rate <= 0 or edge not in approaches:
                continue
            t = traffic_rng.exponential(3600.0 / rate)
            while t < duration_s:
                trips.append((round(t, 2), edge, -1))
                t += traffic_rng.exponential(3600.0 / rate)
    else:
        for episode in range(d.episode_count):
            start = episode * d.episode_interval_s
            order = list(traffic_rng.permutation(approaches))
            for k in range(d.episode_vehicles):
                depart = start + traffic_rng.uniform(0.0, d.episode_jitter_s)
                trips.append((round(depart, 2), str(order[k % len(order)]), episode))
    trips.sort()
    share, count = population.aggressive_share, population.aggressive_count
    if d.mode == "episode" and count is not None:  # the paper's "# aggressive agents": per episode
        sizes = np.bincount([episode for _, _, episode in trips], minlength=d.episode_count)
        drivers = [drv for n in sizes for drv in draw_drivers(int(n), driver_rng, share, count)]
    else:
        drivers = draw_drivers(len(trips), driver_rng, share, count)
    drivers = finish_drivers(drivers, population, seeds)
    width = max(1, len(str(len(trips) - 1)))
    vehicles = []
    for k, ((depart, src, episode), driver) in enumerate(zip(trips, drivers, strict=True)):
        dst = destinations[src][traffic_rng.integers(len(destinations[src]))]
        vehicles.append(
            PlannedVehicle(
                f"veh{k:0{width}d}", depart, src, dst, net.route(src, dst), episode, driver
            )
        )
    return vehicles


def finish_drivers(
    drivers: list[Driver], population: DriversConfig, seeds: SeedPlan
) -> list[Driver]:
    """Drawn drivers made individual: junction risk drawn apart from v (if so set), each
    one's own style noise and strategy, partial deployment, the matched-compliance
    baseline's rule breakers. Each step has its own random stream and draws only when its
    setting is not the default, so the other steps' numbers never shift."""
    p = population
    if p.junction_risk == "independent":
        drivers = redraw_junction_risk(drivers, seeds.rng("junction-risk"))
    drivers = individualise(drivers, seeds.rng("styles"), p.style_noise, p.strategic_share)
    if p.commandable_share < 1.0:
        drivers = deploy(drivers, seeds.rng("deployment"), p.commandable_share)
    if p.sumo_rule_breaking is not None:
        drivers = match_rule_breaking(drivers, seeds.rng("rule-breaking"), p.sumo_rule_breaking)
    return drivers


def vtype_id(vehicle_id: str) -> str:
    """Every vehicle with a driver has a vType of its own, holding its driver's style (in
    routes mode a copy of the user's vType with the style's keys overridden)."""
    return f"t_{vehicle_id}"


GROUND_TRUTH_COLUMNS = (
    "vehicle_id",
    "planned_depart_s",
    "approach",
    "destination",
    "episode",
    "vclass",
    "driver_class",
    "aggressive",
    "valuation",
    "strategic",
    "commandable",
    "breaks_sumo_rules",
)


def ground_truth_frame(vehicles: list[PlannedVehicle]) -> pd.DataFrame:
    """Per-vehicle ground truth for evaluation (never passed to a controller); a vehicle
    without a driver has no driver class and no valuation (NaN)."""
    import pandas as pd  # here, not at the top: planning a run (validate) needs no pandas

    rows = []
    for v in vehicles:
        d = v.driver
        row = {
            "vehicle_id": v.id,
            "planned_depart_s": v.depart_s,
            "approach": v.approach,
            "destination": v.destination,
            "episode": v.episode,
            "vclass": v.vclass,
            "driver_class": d.driver_class if d else None,
            "aggressive": d.aggressive if d else False,
            "valuation": d.valuation if d else float("nan"),
            "strategic": d.strategic if d else False,
            "commandable": d.commandable if d else True,
            "breaks_sumo_rules": d.breaks_sumo_rules if d else None,
        }
        row.update({f"style_{k}": val for k, val in d.vtype_params.items()} if d else {})
        rows.append(row)
    return pd.DataFrame(rows, columns=None if rows else list(GROUND_TRUTH_COLUMNS))


def _given_vehicles(
    given: Sequence[GivenTrip], population: DriversConfig, seeds: SeedPlan
) -> list[PlannedVehicle]:
    """The user's vehicles in departure order; only passenger vehicles get a driver (the
    population's styles are car drivers' styles)."""
    if not given:
        raise ScenarioError("demand.route_files: no vehicle in the given route files")
    trips = sorted(given, key=lambda t: (t.depart_s, t.id))
    cars = [t for t in trips if t.vclass == PASSENGER]
    drivers = draw_drivers(
        len(cars), seeds.rng("drivers"), population.aggressive_share, population.aggressive_count
    )
    drivers = finish_drivers(drivers, population, seeds)
    driver_of = dict(zip((t.id for t in cars), drivers, strict=True))
    return [
        PlannedVehicle(
            t.id, t.depart_s, t.route[0], t.route[-1], t.route, -1, driver_of.get(t.id), t
        )
        for t in trips
    ]
