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
from .base import BehaviorProfile, ProfileScores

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

    def observe(self, snap: Snapshot, profile: BehaviorProfile) -> None:
        """Feed ``snap`` to ``profile``, scoring only the vehicles whose bid may be set now
        (inside a control zone and, at ``zone-entry``, not yet kept): the same bids as
        :meth:`update` with every vehicle scored, for a fraction of the work."""
        if self.mode == "trajectory-max":
            self.update(snap, profile.update(snap))
            return
        rows = self._in_zone(snap, skip_kept=self.mode == "zone-entry")
        scores = profile.update(snap, np.asarray(rows, dtype=np.int64))
        if scores.ids is snap.ids:  # a profile that scores everyone anyway
            self.update(snap, scores)
            return
        self._now = dict(zip(scores.ids, np.maximum(scores.zeta, 0.0).tolist(), strict=True))
        if self.mode == "zone-entry":
            self._kept.update(self._now)  # each of them entered a zone just now
        self._forget(snap)

    def _in_zone(self, snap: Snapshot, skip_kept: bool) -> list[int]:
        lanes, kept, zone = self.zones.lanes, self._kept, self.zones.zone_length_m
        pos, ids = snap.lane_pos_m, snap.ids
        rows = []
        for i, lane in enumerate(snap.lane):
            hit = lanes.get(lane)
            if hit is None or hit[1] - pos[i] > zone or (skip_kept and ids[i] in kept):
                continue
            rows.append(i)
        return rows

    def _forget(self, snap: Snapshot) -> None:
        if len(self._kept) > 2 * len(snap.ids) + 64:  # forget vehicles that left
            present = set(snap.ids)
            self._kept = {v: z for v, z in self._kept.items() if v in present}

    def update(self, snap: Snapshot, scores: ProfileScores) -> None:
        """Take this step's scores of every vehicle (``scores`` aligned with ``snap``)."""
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
        self._forget(snap)

    def bid(self, vehicle: str) -> float:
        """The vehicle's bid now (0 for a vehicle never scored)."""
        if self.mode == "current":
            return self._now.get(vehicle, 0.0)
        return self._kept.get(vehicle, self._now.get(vehicle, 0.0))
