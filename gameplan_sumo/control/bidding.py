"""How each strategy bids in a junction auction (pure; sees only snapshots).

- ``gameplan``: bid = the behaviour profile's zeta (CMetric by default), as the bid memory
  keeps it;
- ``fifo``: bid = time since the vehicle entered the control zone (first come, first served);
- ``random``: bid = a number drawn once per vehicle, independent of its behaviour;
- ``economic``: money (Carlino et al. 2013): each vehicle has a wallet, bids a share of it,
  vehicles queued behind the lead add their bids to the lead's, and a system wallet adds
  funds for waiting; the turn's position-auction payment is taken from the wallet when the
  vehicle is released.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..behavior import BehaviorProfile
from ..behavior.bids import BidMemory
from ..model.snapshot import Snapshot
from .auction import AuctionResult


class Bidder(Protocol):
    """A bidding strategy. ``observe`` sees every snapshot; ``bids`` is asked per auction."""

    def observe(self, snap: Snapshot) -> None: ...

    def bids(
        self,
        junction: str,
        agents: list[str],
        queued: dict[str, list[str]],
        zone_entry_s: dict[str, float],
        now_s: float,
    ) -> dict[str, float]: ...

    def on_release(self, vehicle: str, result: AuctionResult) -> None: ...


class ProfileBids:
    """GamePlan: the bid is the vehicle's behaviour score zeta, as its bid memory keeps it
    (``behavior.bid_memory``: now, at zone entry, or the trajectory's maximum)."""

    def __init__(self, profile: BehaviorProfile, memory: BidMemory) -> None:
        self.profile = profile
        self.memory = memory

    def observe(self, snap: Snapshot) -> None:
        self.memory.observe(snap, self.profile)

    def bids(self, junction, agents, queued, zone_entry_s, now_s):
        return {a: self.memory.bid(a) for a in agents}

    def on_release(self, vehicle, result):
        pass


class FifoBids:
    """First in, first out: the longer in the control zone, the higher the bid [s]."""

    def observe(self, snap):
        pass

    def bids(self, junction, agents, queued, zone_entry_s, now_s):
        return {a: now_s - zone_entry_s.get(a, now_s) for a in agents}

    def on_release(self, vehicle, result):
        pass


@dataclass
class RandomBids:
    """Bids independent of behaviour (the paper's "a driver's height"): uniform, once per vehicle."""

    rng: np.random.Generator
    _bid: dict[str, float] = field(default_factory=dict)

    def observe(self, snap):
        _forget_absent(self._bid, snap)

    def bids(self, junction, agents, queued, zone_entry_s, now_s):
        return {a: self._bid.setdefault(a, float(self.rng.random())) for a in agents}

    def on_release(self, vehicle, result):
        pass


@dataclass
class EconomicBids:
    """Monetary auction with wallets (budgets independent of driving behaviour)."""

    rng: np.random.Generator
    #: Range of the initial wallet [credits].
    wallet_range: tuple[float, float] = (50.0, 150.0)
    #: Share of its wallet a driver bids.
    bid_share: float = 0.1
    #: System wallet: credits added to a lead's bid per second it has waited in the zone.
    subsidy_per_s: float = 0.5
    wallets: dict[str, float] = field(default_factory=dict)
    paid: dict[str, float] = field(default_factory=dict)

    def observe(self, snap):
        _forget_absent(self.wallets, snap)
        _forget_absent(self.paid, snap)

    def _own(self, vehicle: str) -> float:
        if vehicle not in self.wallets:
            self.wallets[vehicle] = float(self.rng.uniform(*self.wallet_range))
        return self.bid_share * self.wallets[vehicle]

    def bids(self, junction, agents, queued, zone_entry_s, now_s):
        out = {}
        for a in agents:
            behind = sum(self._own(q) for q in queued.get(a, ()))
            waited = now_s - zone_entry_s.get(a, now_s)
            out[a] = self._own(a) + behind + self.subsidy_per_s * waited
        return out

    def on_release(self, vehicle, result):
        """Second-price (position-auction) payment, deducted from the wallet."""
        turn = result.turn_of(vehicle)
        pay = min(float(result.payments[turn]), self.wallets.get(vehicle, 0.0))
        self.wallets[vehicle] = self.wallets.get(vehicle, 0.0) - pay
        self.paid[vehicle] = self.paid.get(vehicle, 0.0) + pay


def _forget_absent(per_vehicle: dict[str, float], snap: Snapshot) -> None:
    """Drop vehicles that left the network once they outnumber the ones in it (bounded memory
    for long runs and services; a vehicle never comes back)."""
    if len(per_vehicle) > 2 * len(snap) + 64:
        present = set(snap.ids)
        for v in [v for v in per_vehicle if v not in present]:
            del per_vehicle[v]
