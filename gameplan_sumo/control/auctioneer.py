"""Holding a junction's auction: bids from the strategy's bidder, the turn order from the
position auction, one :class:`~gameplan_sumo.control.events.AuctionHeld` record each (pure)."""

from __future__ import annotations

import numpy as np

from ..model.snapshot import Snapshot
from .auction import run_auction
from .bidding import Bidder
from .events import AuctionHeld, ControllerEvents
from .state import JunctionState


class Auctioneer:
    """Runs the auctions of every junction of one controller, numbering them in order."""

    def __init__(
        self,
        bidder: Bidder,
        strategy: str,
        concurrent: bool,
        rng: np.random.Generator,
        events: ControllerEvents,
    ) -> None:
        self.bidder = bidder
        self.strategy = strategy
        self.concurrent = concurrent
        self.rng = rng
        self.events = events
        self._next_id = 0

    def hold(
        self,
        j: JunctionState,
        snap: Snapshot,
        leads: dict[str, int],
        on_lanes: dict[str, list[int]],
    ) -> None:
        """A new auction among ``j``'s active agents ``leads`` (vehicle -> snapshot index);
        each lead bids with the vehicles queued behind it on its lane."""
        now = snap.time_s
        agents = sorted(leads)
        queued = {}
        for idx in on_lanes.values():
            lane_vehicles = sorted(idx, key=lambda i: -snap.lane_pos_m[i])
            if snap.ids[lane_vehicles[0]] in leads:
                queued[snap.ids[lane_vehicles[0]]] = [snap.ids[i] for i in lane_vehicles[1:]]
        bids = self.bidder.bids(j.model.id, agents, queued, j.zone_entry_s, now)
        j.result = run_auction(bids, self.rng)
        j.auction_id = self._next_id
        self._next_id += 1
        self.events.auctions.append(
            AuctionHeld(
                auction_id=j.auction_id,
                junction=j.model.id,
                time_s=now,
                strategy=self.strategy,
                concurrent=self.concurrent,
                order=j.result.order,
                bids=tuple(j.result.bids.tolist()),
                slot_quality=tuple(j.result.slot_quality.tolist()),
                payments=tuple(j.result.payments.tolist()),
                released_before=tuple(sorted(j.released)),
            )
        )
