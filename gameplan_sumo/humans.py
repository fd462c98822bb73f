"""The simulated humans' side of a controlled junction: who complies and who breaks form.

This module knows the hidden valuations; the controller never sees it. The defection
model (``docs/experiment-design.md``): while held as an active agent, driver i *envies*
when a driver with a lower true valuation was given an earlier turn (released at the same
junction while i waited, or ahead of i in the announced order). An envious driver breaks
form with probability rate per second

    lambda_i = base_rate_per_s * v_i * (1 + waited_s / wait_scale_s),

and then drives through ignoring the hold and the right of way (speed mode 55); whether
that ends in a collision is for SUMO's physics and collision check to decide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .controller import Command, Release, SetSpeedMode, SpeedMode
from .observation import Snapshot


@dataclass(frozen=True)
class IncentiveSettings:
    """Parameters of the defection model (scenario section ``incentive``)."""

    #: Defection rate of an envious driver with v = 1 who has just stopped [1/s].
    base_rate_per_s: float = 0.05
    #: The rate grows by base_rate each time the driver has waited this long [s].
    wait_scale_s: float = 10.0


@dataclass
class EnviousDrivers:
    """Decides, every step, which held drivers break form."""

    valuations: dict[str, float]
    settings: IncentiveSettings
    rng: np.random.Generator
    step_length_s: float
    #: vehicle -> time it became a held active agent
    waiting_since: dict[str, float] = field(default_factory=dict)
    #: One dict per defection: time, vehicle, junction, auction, envied vehicle, waited time.
    log: list[dict[str, Any]] = field(default_factory=list)

    def step(self, snap: Snapshot, controller: Any) -> list[Command]:
        now, cmds = snap.time_s, []
        index = {v: i for i, v in enumerate(snap.ids)}
        held_now = set()
        for jid in controller.junctions:
            order = controller.turn_order(jid)
            for v in controller.held_agents(jid):
                held_now.add(v)
                since = self.waiting_since.setdefault(v, now)
                vi = self.valuations.get(v)
                if vi is None:
                    continue  # not one of our drivers (e.g. a vehicle from an extra route file)
                earlier = controller.released_since(jid, since)
                if v in order:
                    earlier += list(order[: order.index(v)])
                envied = [u for u in earlier if self.valuations.get(u, math.inf) < vi]
                if not envied:
                    continue
                waited = now - since
                rate = (
                    self.settings.base_rate_per_s * vi * (1.0 + waited / self.settings.wait_scale_s)
                )
                if self.rng.random() < 1.0 - math.exp(-rate * self.step_length_s):
                    i = index.get(v)
                    link = None
                    if i is not None:
                        model = controller.junctions[jid].model
                        found = model.link_for(
                            snap.lane[i], snap.next_edge[i] if snap.next_edge else ""
                        )
                        link = found.index if found else None
                    controller.note_defection(v, jid, link)
                    self.log.append(
                        {
                            "time_s": now,
                            "vehicle": v,
                            "junction": jid,
                            "auction_id": controller.auction_of(jid),
                            "envied": envied[0],
                            "waited_s": round(waited, 3),
                            "valuation": vi,
                        }
                    )
                    cmds += [Release(v), SetSpeedMode(v, SpeedMode.defector())]
        for v in [v for v in self.waiting_since if v not in held_now]:
            del self.waiting_since[v]
        return cmds
