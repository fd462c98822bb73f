"""The controller's mutable state of one junction (see ``gameplan_sumo/control/turns.py``).

Only :class:`JunctionState`'s own methods change who is held, released or committed, so the
bookkeeping of a release is written once.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from ..model.network import JunctionModel
from .auction import AuctionResult

#: Where a released vehicle is: (how far along its movement's path its rear is [m], its
#: length [m], its speed [m/s]).
Occupant = tuple[float, float, float]
#: A movement taken at a junction, and where its vehicle is.
Taken = tuple[int | None, float, float, float]
#: A vehicle not on the junction yet: it blocks every foe.
_NOT_ON_IT: Occupant = (-math.inf, 0.0, 0.0)


@dataclass
class JunctionState:
    """Mutable per-junction state of the controller."""

    model: JunctionModel
    held: set[str] = field(default_factory=set)
    #: Released (or otherwise entered) vehicles not yet off the junction -> their link index.
    released: dict[str, int | None] = field(default_factory=dict)
    zone_entry_s: dict[str, float] = field(default_factory=dict)
    #: When each vehicle first became an active agent (lead inside the zone) [s].
    active_since: dict[str, float] = field(default_factory=dict)
    agents: frozenset[str] = frozenset()
    result: AuctionResult | None = None
    auction_id: int = -1
    #: Flowing vehicles currently slowed down to open a gap.
    slowed: set[str] = field(default_factory=set)
    #: Vehicles let go at a junction upstream into an approach of this one too short to stop
    #: on, not here yet -> (the movements they may take here, the junction they come from,
    #: the lane they come onto).
    committed: dict[str, tuple[tuple[int, ...], str, str]] = field(default_factory=dict)
    last_progress_s: float = 0.0

    @property
    def idle(self) -> bool:
        """Nothing held, released, slowed, committed or waiting here."""
        return not (self.held or self.released or self.slowed or self.agents or self.committed)

    def rest(self, now_s: float) -> None:
        """Nobody is here: nothing to remember; the watchdog counts from the next arrival."""
        self.zone_entry_s.clear()
        self.active_since.clear()
        self.last_progress_s = now_s

    def release(self, vehicle: str, link: int | None, progress_s: float | None) -> None:
        """``vehicle`` goes onto the junction on movement ``link`` (None: unknown); with
        ``progress_s`` [s] it counts as the junction's latest progress (for the watchdog)."""
        self.held.discard(vehicle)
        self.released[vehicle] = link
        if progress_s is not None:
            self.last_progress_s = progress_s

    def left(self, vehicle: str, now_s: float) -> int | None:
        """A released ``vehicle`` has left the junction: forget it; return its movement."""
        link = self.released.pop(vehicle)
        self.forget(vehicle)
        self.last_progress_s = now_s
        return link

    def forget(self, vehicle: str) -> None:
        """``vehicle`` is gone (left, teleported or removed): no hold, no waiting time."""
        self.held.discard(vehicle)
        self.zone_entry_s.pop(vehicle, None)
        self.active_since.pop(vehicle, None)

    def busy(self, lane: str = "") -> list[int | None]:
        """Movements taken here: released vehicles still on the junction, and every movement
        a vehicle committed here may take (but not for vehicles on ``lane``, the lane it
        comes onto: they are ahead of it)."""
        busy = list(self.released.values())
        for links, _, onto in self.committed.values():
            if onto != lane:
                busy += links
        return busy

    def occupancy(self, where: dict[str, Occupant], lane: str = "") -> list[Taken]:
        """Like :meth:`busy`, each movement with where its vehicle is (``where``; not on the
        junction yet where unknown)."""
        out = [(link, *where.get(v, _NOT_ON_IT)) for v, link in self.released.items()]
        for links, _, onto in self.committed.values():
            if onto != lane:
                out += [(link, *_NOT_ON_IT) for link in links]
        return out

    def blocked(
        self,
        link: int | None,
        occupancy: list[Taken],
        reach_s: Callable[[float], float] | None = None,
        margin_s: float = 0.0,
    ) -> bool:
        """Is movement ``link`` blocked by a vehicle of ``occupancy`` (an unknown movement,
        on either side, by every one)? With ``reach_s`` (the time [s] the vehicle that would
        take ``link`` needs to get that far [m] into its path), a vehicle in the box does
        not block a crossing it will have cleared at its speed ``margin_s`` before that."""
        if link is None:
            return bool(occupancy)
        model = self.model
        for a, rear, length, speed in occupancy:
            if a is None:
                return True
            if not model.blocks(a, link, rear, length):
                continue
            if reach_s is not None and rear > -math.inf:
                at, clear = model.crossing_at_m(link, a), model.clear_after_m(a, link)
                clears_s = math.inf if clear is None else (clear - rear) / max(speed, 0.1)
                if at is not None and clears_s + margin_s < reach_s(at):
                    continue  # it will be past the crossing before the other gets there
            return True
        return False

    def waiting(self) -> list[str]:
        """The turn order's vehicles that have not gone yet (first to go first)."""
        if self.result is None:
            return []
        return [v for v in self.result.order if v not in self.released]
