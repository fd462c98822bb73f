"""The simulated humans' side of controlled junctions: who complies and who breaks form.

This module knows the hidden valuations; the controller never sees it.

- **Complying** (both compliance modes): a driver who reaches a controlled junction follows
  the controller: it waits when held, goes when released, and takes no junction-model
  gambles there (its ``jmIgnoreFoeProb``, ``jmIgnoreJunctionFoeProb`` and impatience are set
  to 0 from the moment it is seen on a controlled approach). Under full compliance every
  collision is therefore a controller failure.
- **Breaking form** (``compliance: incentive``, ``docs/experiment-design.md``): while held as
  an active agent, driver i *envies* when a driver with a lower true valuation was given an
  earlier turn (ranked ahead of i in an auction i took part in while waiting). An envious
  driver breaks form with probability rate per second

      lambda_i = base_rate_per_s * v_i * (1 + waited_s / wait_scale_s)

  and then drives through ignoring the hold and the right of way (speed mode 55); whether
  that ends in a collision is for SUMO's physics and collision check to decide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.events import TurnOrderControl
from ..model.commands import Command, Release, SetJunctionRisk, SetSpeedMode, SpeedMode
from ..model.snapshot import Snapshot
from .demand import vtype_id
from .settings import IncentiveConfig


@dataclass(frozen=True)
class Defection:
    """A held driver who broke form (drivers' side: it knows the valuations)."""

    time_s: float
    vehicle: str
    junction: str
    #: The auction in force at the junction when it went.
    auction_id: int
    #: A driver with a lower valuation that was ranked ahead of it.
    envied: str
    #: How long it had waited as a held agent [s].
    waited_s: float
    valuation: float


@dataclass
class Drivers:
    """The drivers of a controlled run. ``defect=False``: full compliance."""

    valuations: dict[str, float]
    settings: IncentiveConfig
    rng: np.random.Generator
    step_length_s: float
    defect: bool = True
    #: vehicle -> time it became a held active agent
    waiting_since: dict[str, float] = field(default_factory=dict)
    #: vehicle -> vehicles ranked ahead of it while it waited
    ranked_ahead: dict[str, set[str]] = field(default_factory=dict)
    complying: set[str] = field(default_factory=set)
    defections: list[Defection] = field(default_factory=list)

    def step(self, snap: Snapshot, controller: TurnOrderControl) -> list[Command]:
        cmds = self._comply(snap, controller)
        if self.defect:
            cmds += self._defect(snap, controller)
        return cmds

    def _comply(self, snap: Snapshot, controller: TurnOrderControl) -> list[Command]:
        cmds: list[Command] = []
        lanes = controller.controlled_lanes
        for v, lane in zip(snap.ids, snap.lane, strict=True):
            if lane in lanes and v not in self.complying and v in self.valuations:
                self.complying.add(v)
                cmds.append(SetJunctionRisk(v, vtype_id(v), 0.0, 0.0, 0.0))
        if len(self.complying) > 4 * max(len(snap.ids), 64):  # forget vehicles that left
            self.complying &= set(snap.ids)
        return cmds

    def _defect(self, snap: Snapshot, controller: TurnOrderControl) -> list[Command]:
        now, cmds = snap.time_s, []
        index = {v: i for i, v in enumerate(snap.ids)}
        held_now = set()
        for jid in controller.junction_ids:
            order = controller.turn_order(jid)
            for v in controller.held_agents(jid):
                held_now.add(v)
                since = self.waiting_since.setdefault(v, now)
                ahead = self.ranked_ahead.setdefault(v, set())
                if v in order:
                    ahead.update(order[: order.index(v)])
                vi = self.valuations.get(v)
                if vi is None:
                    continue  # not one of our drivers (e.g. a vehicle from an extra route file)
                envied = sorted(u for u in ahead if self.valuations.get(u, math.inf) < vi)
                if not envied:
                    continue
                waited = now - since
                rate = (
                    self.settings.base_rate_per_s * vi * (1.0 + waited / self.settings.wait_scale_s)
                )
                if self.rng.random() >= 1.0 - math.exp(-rate * self.step_length_s):
                    continue
                i = index.get(v)
                link = None
                if i is not None:
                    nxt = snap.next_edge[i] if snap.next_edge else ""
                    link = controller.movement(jid, snap.lane[i], nxt)
                controller.note_defection(v, jid, link, now)
                self.defections.append(
                    Defection(
                        now, v, jid, controller.auction_of(jid), envied[0], round(waited, 3), vi
                    )
                )
                cmds += [Release(v), SetSpeedMode(v, SpeedMode.defector())]
        for v in [v for v in self.waiting_since if v not in held_now]:
            del self.waiting_since[v]
            self.ranked_ahead.pop(v, None)
        return cmds
