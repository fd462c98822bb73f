"""The run's random streams, by name: each draws from its own child of the scenario seed.

Every stream has a fixed slot number, written here once. A new stream takes a new slot,
so adding one can never shift the numbers another stream draws (streams used to be
allocated by position, where one more ``spawn`` silently changed the others).
SUMO's own generator is seeded separately, with ``--seed`` = the scenario seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

Stream = Literal[
    "traffic",
    "drivers",
    "control",
    "humans",
    "styles",
    "junction-risk",
    "deployment",
    "rule-breaking",
    "advice",
]

#: stream -> its child slot of the scenario seed (never reuse or renumber a slot).
STREAM_SLOTS: dict[str, int] = {
    "traffic": 0,  # demand: departure times, approaches, destinations
    "drivers": 1,  # population: classes, valuations
    "control": 2,  # controller: tie-breaks, random bids, wallets
    "humans": 3,  # simulated drivers' reactions: defections
    "styles": 4,  # each driver's own style around its class's; strategic drivers
    "junction-risk": 5,  # drivers.junction_risk: independent: each driver's own risk draw
    "deployment": 6,  # drivers.commandable_share: which vehicles the controller can command
    "rule-breaking": 7,  # drivers.sumo_rule_breaking: who breaks SUMO's rules
    "advice": 8,  # drivers.advice_speed_noise: each driver's share of advised speeds
}


@dataclass(frozen=True)
class SeedPlan:
    """Named random streams of one run, all derived from ``seed``."""

    seed: int

    def rng(self, stream: Stream) -> np.random.Generator:
        """A fresh generator for ``stream`` (the same numbers each time it is asked for)."""
        try:
            slot = STREAM_SLOTS[stream]
        except KeyError:
            raise KeyError(
                f"unknown random stream {stream!r} (known: {', '.join(STREAM_SLOTS)})"
            ) from None
        return np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(slot,)))
