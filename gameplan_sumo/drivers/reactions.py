"""The simulated humans' side of controlled junctions: who complies, who breaks form, and
who games the auction.

This module knows the hidden valuations; the controller never sees it. Each driver decides
from its own data and what it perceives (``triggers.Perception``); only the labelled
``envy-oracle`` ablation compares hidden valuations, and only the labelled ``oracle``
strategy is handed them (``Drivers.connect``), through the same lookup.

- **Complying** (both compliance modes): a driver who reaches a controlled junction follows
  the controller: it waits when held, goes when released, and takes no junction-model
  gambles there (its ``jmIgnoreFoeProb``, ``jmIgnoreJunctionFoeProb`` and impatience are set
  to 0 from the moment it is seen on a controlled approach; ``incentive.complier_risk:
  kept`` leaves them). Under full compliance with zeroed risk every collision is therefore a
  controller failure. A vehicle the controller cannot command (``drivers.commandable_share``)
  is never a complier, a held driver or a defector: it drives by SUMO's rules.
- **Breaking form** (``compliance: incentive``): while held as an active agent, a driver
  breaks form at the hazard rate of the scenario's trigger (``incentive.trigger``). It then
  ignores the hold and drives with its own SUMO junction model again (its style's
  jmIgnore* and impatience, SUMO's right-of-way checks on: ``incentive.hazard:
  own-junction-model``), or blind (speed mode 55, the ablation ``blind``). Whether that
  ends in a collision is for SUMO's physics and collision check to decide. How the hazard
  depends on the driver's own v is ``incentive.hazard_shape``.
- **Strategic drivers** (``drivers.strategic_share``): conservative drivers who speed up on
  the approach to a controlled junction (``strategic_range_m`` before its control zone), so
  that their profile looks aggressive when the auction reads it, and calm down in the zone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.events import TurnOrderControl
from ..control.oracle import ReadsHiddenValuations
from ..model.agents import ActiveAgentIndex, JunctionTraffic
from ..model.commands import (
    Command,
    Release,
    SetJunctionRisk,
    SetSpeedFactor,
    SetSpeedMode,
    SpeedMode,
)
from ..model.snapshot import Snapshot
from .advice import AdviceFollowing
from .demand import vtype_id
from .deployment import Deployment
from .population import Driver
from .settings import IncentiveConfig
from .triggers import Perception, hazard_weights, make_trigger

#: How much faster a strategic driver drives on the approach (speed factor multiplier).
STRATEGIC_SPEEDUP = 1.35
#: A vehicle slower than this inside a control zone has joined the wait [m/s].
WAITING_SPEED_M_S = 0.5


@dataclass(frozen=True)
class Defection:
    """A held driver who broke form (drivers' side: it knows the valuations)."""

    time_s: float
    vehicle: str
    junction: str
    #: The auction in force at the junction when it went.
    auction_id: int
    trigger: str
    #: How long it had waited as a held agent [s].
    waited_s: float
    valuation: float
    #: Vehicles it had seen join the wait after it and go first.
    overtaken_by: int


@dataclass
class _Driver:
    """One simulated driver's own data and what it has perceived."""

    valuation: float
    style: dict[str, float]
    strategic: bool
    waiting_since: float | None = None
    #: Vehicles it saw join the wait after it and go onto the junction first.
    overtaken_by: set[str] = field(default_factory=set)
    #: envy-oracle only: vehicles ranked ahead of it while it waited.
    ranked_ahead: set[str] = field(default_factory=set)
    speeding: bool = False


class Drivers:
    """The drivers of a controlled run. ``defect=False``: full compliance."""

    def __init__(
        self,
        drivers: dict[str, Driver],
        settings: IncentiveConfig,
        rng: np.random.Generator,
        step_length_s: float,
        zones: ActiveAgentIndex,
        defect: bool = True,
        strategic_range_m: float = 150.0,
        advice: AdviceFollowing | None = None,
    ) -> None:
        self._drivers = {
            vid: _Driver(d.valuation, d.vtype_params, d.strategic) for vid, d in drivers.items()
        }
        #: Partial deployment: vehicles the controller cannot command. They drive by SUMO's
        #: rules with their own junction risk: never made compliers, never held, never defect.
        self.deployment = Deployment(frozenset(v for v, d in drivers.items() if not d.commandable))
        self.uncommandable = self.deployment.uncommandable
        self.settings = settings
        self.trigger = make_trigger(settings)
        #: vehicle -> the factor standing for v in its hazard (``incentive.hazard_shape``).
        self._weight = hazard_weights(
            {vid: (d.driver_class, d.valuation) for vid, d in drivers.items()},
            settings.hazard_shape,
        )
        self.rng = rng
        self.step_length_s = step_length_s
        self.zones = zones
        self.defect = defect
        self.strategic_range_m = strategic_range_m
        self._any_strategic = any(d.strategic for d in self._drivers.values())
        #: How they follow speed advice (None: at once and exactly).
        self.advice = advice
        self.complying: set[str] = set()
        self.defections: list[Defection] = []
        #: Drivers currently held (with a waiting time running).
        self._waiting: set[str] = set()
        #: junction -> vehicle -> when it was first seen waiting in the zone [s] (visible).
        self._joined: dict[str, dict[str, float]] = {j: {} for j in zones.junction_ids}
        #: junction -> vehicles seen on the junction (internal lanes) so far.
        self._entered: dict[str, set[str]] = {j: set() for j in zones.junction_ids}

    def follow(self, commands: list[Command], snap: Snapshot) -> list[Command]:
        """The controller's ``commands`` as the drivers carry them out (speed advice late and
        not exactly, ``drivers/advice.py``)."""
        return commands if self.advice is None else self.advice.follow(commands, snap)

    def step(self, snap: Snapshot, controller: TurnOrderControl) -> list[Command]:
        cmds = self._comply(snap, controller)
        if not (self.defect or self._any_strategic):
            return cmds  # full compliance and nobody gaming: nothing to perceive
        traffic = self.zones.traffic(snap)
        cmds += self._strategic(snap, traffic)
        if self.defect:
            self._perceive(snap, traffic, controller)
            cmds += self._defect(snap, controller)
        return cmds

    def _comply(self, snap: Snapshot, controller: TurnOrderControl) -> list[Command]:
        cmds: list[Command] = []
        lanes = controller.controlled_lanes
        for v, lane in zip(snap.ids, snap.lane, strict=True):
            if lane in lanes and v not in self.complying and v in self._drivers:
                if v in self.uncommandable:
                    continue
                self.complying.add(v)
                if self.settings.complier_risk == "zeroed":
                    cmds.append(SetJunctionRisk(v, vtype_id(v), 0.0, 0.0, 0.0))
        if len(self.complying) > 4 * max(len(snap.ids), 64):  # forget vehicles that left
            self.complying &= set(snap.ids)
        return cmds

    def _strategic(self, snap: Snapshot, traffic: dict[str, JunctionTraffic]) -> list[Command]:
        """Strategic drivers speed up before the control zone and calm down inside it."""
        cmds: list[Command] = []
        pos, zone = snap.lane_pos_m, self.zones.zone_length_m
        for t in traffic.values():
            for lane, on_lane in t.on_lanes.items():
                length = self.zones.lane_length_m(lane)
                for i in on_lane:
                    d = self._drivers.get(snap.ids[i])
                    if d is None or not d.strategic:
                        continue
                    to_go = length - pos[i]
                    speeding = zone < to_go <= zone + self.strategic_range_m
                    if speeding != d.speeding:
                        d.speeding = speeding
                        own = d.style.get("speedFactor", 1.0)
                        factor = own * STRATEGIC_SPEEDUP if speeding else own
                        cmds.append(SetSpeedFactor(snap.ids[i], factor))
        return cmds

    def _perceive(
        self, snap: Snapshot, traffic: dict[str, JunctionTraffic], controller: TurnOrderControl
    ) -> None:
        """What held drivers see: who joins the wait at their junction, and who goes first."""
        now, speed, pos = snap.time_s, snap.speed_m_s, snap.lane_pos_m
        present = set(snap.ids)
        for jid, t in traffic.items():
            joined, entered = self._joined[jid], self._entered[jid]
            for lane, on_lane in t.on_lanes.items():
                for i in on_lane:
                    if speed[i] < WAITING_SPEED_M_S and self.zones.in_zone(lane, pos[i]):
                        joined.setdefault(snap.ids[i], now)
            newcomers = [snap.ids[i] for i in t.inside if snap.ids[i] not in entered]
            entered.update(newcomers)
            if newcomers:
                for v in controller.held_agents(jid):
                    d, mine = self._drivers.get(v), joined.get(v)
                    if d is None or mine is None:
                        continue
                    d.overtaken_by.update(u for u in newcomers if joined.get(u, -1.0) > mine)
            if len(entered) > 4 * max(len(present), 64):  # forget vehicles that left
                entered &= present
                self._joined[jid] = {v: s for v, s in joined.items() if v in present}

    def hazard_rates(
        self, snap: Snapshot, controller: TurnOrderControl
    ) -> dict[str, tuple[str, float, Perception]]:
        """Held agent -> (junction, trigger rate [1/s], what it perceived), in junction order;
        starts the waiting clock of newly held drivers."""
        now, rates = snap.time_s, {}
        for jid in controller.junction_ids:
            order = controller.turn_order(jid)
            for v in controller.held_agents(jid):
                d = self._drivers.get(v)
                if d is None or v in self.uncommandable:
                    continue  # not one of our drivers (e.g. a vehicle from an extra route file)
                if d.waiting_since is None:
                    d.waiting_since = now
                    self._waiting.add(v)
                envied = False
                if self.trigger.uses_hidden_information:  # the labelled oracle ablation
                    if v in order:
                        d.ranked_ahead.update(order[: order.index(v)])
                    envied = any(self._oracle_valuation(u) < d.valuation for u in d.ranked_ahead)
                seen = Perception(
                    d.valuation,
                    now - d.waiting_since,
                    len(d.overtaken_by),
                    envied,
                    None if self.settings.hazard_shape == "proportional" else self._weight[v],
                )
                rates[v] = (jid, self.trigger.rate_per_s(seen), seen)
        return rates

    def hidden_valuation(self, vehicle: str) -> float | None:
        """Another driver's hidden valuation (None: no simulated driver). The one audited
        read of ground truth on behalf of someone else: the envy-oracle trigger's, and the
        oracle strategy's once :meth:`connect` has handed it over."""
        other = self._drivers.get(vehicle)
        return other.valuation if other is not None else None

    def connect(self, controller: object) -> None:
        """Hand :meth:`hidden_valuation` to a controller that declares it reads hidden
        information (the ``oracle`` ablation); any other controller is handed nothing."""
        if isinstance(controller, ReadsHiddenValuations) and controller.uses_hidden_information:
            controller.connect_valuations(self.hidden_valuation)

    def _oracle_valuation(self, vehicle: str) -> float:
        """Another driver's hidden valuation: for the envy-oracle ablation only."""
        v = self.hidden_valuation(vehicle)
        return math.inf if v is None else v

    def _defect(self, snap: Snapshot, controller: TurnOrderControl) -> list[Command]:
        now, cmds = snap.time_s, []
        index = {v: i for i, v in enumerate(snap.ids)}
        rates = self.hazard_rates(snap, controller)
        for v, (jid, rate, seen) in rates.items():
            if rate <= 0 or self.rng.random() >= 1.0 - math.exp(-rate * self.step_length_s):
                continue
            i = index.get(v)
            link = None
            if i is not None:
                nxt = snap.next_edge[i] if snap.next_edge else ""
                link = controller.movement(jid, snap.lane[i], nxt)
            controller.note_defection(v, jid, link, now)
            self.defections.append(
                Defection(
                    now,
                    v,
                    jid,
                    controller.auction_of(jid),
                    self.trigger.name,
                    round(seen.waited_s, 3),
                    seen.valuation,
                    seen.overtaken_by,
                )
            )
            cmds += self._break_form(v)
        for v in [v for v in self._waiting if v not in rates]:  # no longer held
            d = self._drivers[v]
            d.waiting_since = None
            d.ranked_ahead.clear()
            d.overtaken_by.clear()
            self._waiting.discard(v)
        return cmds

    def _break_form(self, v: str) -> list[Command]:
        """Go now: blind (ablation), or with the driver's own junction model back on."""
        if self.advice is not None:
            self.advice.forget(v)  # and no more speed advice
        if self.settings.hazard == "blind":
            return [Release(v), SetSpeedMode(v, SpeedMode.defector())]
        style = self._drivers[v].style
        risk = SetJunctionRisk(
            v,
            vtype_id(v),
            style.get("jmIgnoreFoeProb", 0.0),
            style.get("jmIgnoreJunctionFoeProb", 0.0),
            style.get("impatience", 0.0),
        )
        return [Release(v), SetSpeedMode(v, SpeedMode.default()), risk]
