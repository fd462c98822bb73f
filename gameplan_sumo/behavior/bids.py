"""What an auction sees of a vehicle's profile: its bid.

A profile's rolling zeta describes the last few seconds. A vehicle held at a stop line
stands still, so its window fills with zeros and zeta collapses while it waits: re-auctions
would then rank waiting vehicles by noise. ``bid_memory`` says which zeta a bid uses:

- ``current``: zeta now;
- ``zone-entry``: zeta when the vehicle first came within the control zone of a junction
  (its approach, before it braked for a hold), kept until it leaves the network;
- ``trajectory-max``: the highest zeta seen since the vehicle was first observed.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..model.agents import ActiveAgentIndex
from ..model.snapshot import Snapshot
from .base import ProfileScores

BidMemoryMode = Literal["current", "zone-entry", "trajectory-max"]
BID_MEMORY_MODES: tuple[str, ...] = ("current", "zone-entry", "trajectory-max")


class BidMemory:
    """Turns each step's scores into the bid an auction would see (pure; snapshots only)."""

    def __init__(self, mode: BidMemoryMode, zones: ActiveAgentIndex) -> None:
        if mode not in BID_MEMORY_MODES:
            raise ValueError(f"unknown bid memory {mode!r} (known: {', '.join(BID_MEMORY_MODES)})")
        self.mode = mode
        self.zones = zones
        self._now: dict[str, float] = {}
        self._kept: dict[str, float] = {}

    def update(self, snap: Snapshot, scores: ProfileScores) -> None:
        zeta = np.maximum(scores.zeta, 0.0)
        self._now = dict(zip(snap.ids, zeta.tolist(), strict=True))
        if self.mode == "trajectory-max":
            kept = self._kept
            for vid, z in self._now.items():
                if z > kept.get(vid, -1.0):
                    kept[vid] = z
        elif self.mode == "zone-entry":
            lanes, kept = self.zones.lanes, self._kept
            for i, (vid, lane) in enumerate(zip(snap.ids, snap.lane, strict=True)):
                entered = lane in lanes and self.zones.in_zone(lane, snap.lane_pos_m[i])
                if entered and vid not in kept:
                    kept[vid] = float(zeta[i])
        if len(self._kept) > 2 * len(self._now) + 64:  # forget vehicles that left
            self._kept = {v: z for v, z in self._kept.items() if v in self._now}

    def bid(self, vehicle: str) -> float:
        """The vehicle's bid now (0 for a vehicle never scored)."""
        if self.mode == "current":
            return self._now.get(vehicle, 0.0)
        return self._kept.get(vehicle, self._now.get(vehicle, 0.0))
