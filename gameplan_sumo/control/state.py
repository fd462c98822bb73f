"""The controller's mutable state of one junction (see ``gameplan_sumo/control/turns.py``).

Only :class:`JunctionState`'s own methods change who is held, released or committed, so the
bookkeeping of a release is written once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

from ..model.network import JunctionModel, Lane
from ..model.snapshot import Snapshot
from .auction import AuctionResult
from .timing import MIN_SHARE_OF_LIMIT, SHORT_VEHICLE_M, earliest_s

if TYPE_CHECKING:
    from .network import ControlledNetwork

#: Where a released vehicle is: (how far along its movement's path its rear is [m], its
#: length [m], its speed [m/s]).
Occupant = tuple[float, float, float]
#: A movement taken at a junction, and where its vehicle is.
Taken = tuple[int | None, float, float, float]


class Mover(Protocol):
    """A vehicle that may be let go: bounds on when it is where on its path."""

    def reach_s(self, into_box_m: float) -> float: ...

    def clear_s(self, clear_at_m: float) -> float: ...


#: A vehicle slower than this is standing (queued, or waiting to turn) [m/s].
STANDING_M_S = 1.0

#: A vehicle not on the junction yet, or where it is not known: it blocks every foe.
_NOT_ON_IT: Occupant = (-math.inf, 0.0, 0.0)


class _HeldFront:
    """Per incoming lane, how far along it the foremost held vehicle is [m] (-inf: none),
    worked out once per lane and step."""

    def __init__(self, held: set[str], snap: Snapshot, on_lanes: dict[str, list[int]]):
        self.held, self.snap, self.on_lanes = held, snap, on_lanes
        self._front: dict[str, float] = {}

    def of(self, lane: str) -> float:
        front = self._front.get(lane)
        if front is None:
            ids, pos_of = self.snap.ids, self.snap.lane_pos_m
            held = [float(pos_of[k]) for k in self.on_lanes.get(lane, ()) if ids[k] in self.held]
            front = self._front[lane] = max(held, default=-math.inf)
        return front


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
    #: Held vehicles given a speed to arrive at their turn (``control.pacing``) -> that speed.
    paced: dict[str, float] = field(default_factory=dict)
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

    def stuck_since(self, pending: list[str], now_s: float) -> float:
        """Since when nothing has moved here while a held agent of ``pending`` waited [s]:
        the later of the latest progress and the first still-held agent's arrival (one that
        just came has not waited, however long ago anything moved)."""
        held = [self.active_since.get(v, now_s) for v in pending if v in self.held]
        return max(self.last_progress_s, min(held, default=now_s))

    def whereabouts(
        self,
        snap: Snapshot,
        on_lanes: dict[str, list[int]],
        index_of: dict[str, int],
        network: ControlledNetwork,
    ) -> tuple[dict[str, Occupant], frozenset[str]]:
        """Released vehicles -> (how far along their path their rear is, their length) [m],
        their speed [m/s]; and those queued behind a held vehicle on their approach (one
        whose hold was refused, say): they cannot get there before it. ``index_of``: vehicle
        -> its index in ``snap``. A released vehicle that changed lanes since is moved to
        the movement it really takes."""
        if not self.released:
            return {}, frozenset()
        model, out, queued = self.model, {}, set()
        pos_of = snap.lane_pos_m
        front = _HeldFront(self.held, snap, on_lanes)
        for v, link in list(self.released.items()):
            i = index_of.get(v)
            if i is None:
                continue
            lane, pos = snap.lane[i], float(pos_of[i])
            if self._behind_a_hold(snap, i, link, front):
                queued.add(v)
                continue
            if not model.path_length_m:
                continue
            taken = model.path_link(lane)
            if taken is not None and taken != link:
                link = self.released[v] = taken  # it blocks what it really crosses
            if link is not None:
                length = snap.length_of(i)
                rear = model.rear_progress_m(link, lane, pos, length)
                if rear == -math.inf and network.junction_of.get(lane) == model.id:
                    rear = pos - network.stop_line_m[lane] - length  # on its way in
                out[v] = (rear, length, float(snap.speed_m_s[i]))
        return out, frozenset(queued)

    def _behind_a_hold(self, snap: Snapshot, i: int, link: int | None, front: _HeldFront) -> bool:
        """Is released vehicle ``i`` of ``snap`` queued behind a held one: ahead of it on its
        lane, or (on its way to the approach its movement ``link`` starts from: on a feeder,
        or through another junction) anywhere on that approach?"""
        lane = snap.lane[i]
        if front.of(lane) > snap.lane_pos_m[i]:
            return True
        if link is None:
            return False
        start = self.model.links_by_index()[link].from_lane
        if lane == start or front.of(start) == -math.inf:
            return False
        if start in self.model.feeds(lane):
            return True
        upstream = lane not in front.on_lanes and bool(snap.next_edge)
        return upstream and snap.next_edge[i] == Lane.of(start).edge

    def forget(self, vehicle: str) -> None:
        """``vehicle`` is gone (left, teleported or removed): no hold, no waiting time."""
        self.held.discard(vehicle)
        self.zone_entry_s.pop(vehicle, None)
        self.active_since.pop(vehicle, None)
        self.paced.pop(vehicle, None)

    def busy(self, lane: str = "") -> list[int | None]:
        """Movements taken here: released vehicles still on the junction, and every movement
        a vehicle committed here may take (but not for vehicles on ``lane``, the lane it
        comes onto: they are ahead of it)."""
        return [link for link, *_ in self.occupancy({}, lane)]

    def occupancy(
        self, where: dict[str, Occupant], lane: str = "", queued: frozenset[str] = frozenset()
    ) -> list[Taken]:
        """Like :meth:`busy`, each movement with where its vehicle is (``where``; not on the
        junction yet where unknown), leaving out the ``queued`` ones (behind a held vehicle
        on their approach, they cannot get there before it)."""
        out = [
            (link, *where.get(v, _NOT_ON_IT))
            for v, link in self.released.items()
            if v not in queued
        ]
        for links, _, onto in self.committed.values():
            if onto != lane:
                out += [(link, *_NOT_ON_IT) for link in links]
        return out

    def inside(self, occupancy: list[Taken]) -> list[Taken]:
        """Those of ``occupancy`` known to have their front inside the box."""
        length_of = self.model.path_length_of_m
        return [t for t in occupancy if 0.0 < t[1] + t[2] < length_of(t[0])]

    def standing_inside(self, occupancy: list[Taken]) -> list[Taken]:
        """Those of ``occupancy`` inside the box and standing there."""
        return [t for t in self.inside(occupancy) if t[3] < STANDING_M_S]

    def may_stand_in_path(self, link: int, occupancy: list[Taken], crawl_m_s: float) -> bool:
        """May a vehicle of ``occupancy`` whose path meets movement ``link`` stand, or crawl,
        in its way: one of unknown movement, one not in view (let go upstream), one standing in
        the box, one that may wait at its internal stop before it is past, or one slower than
        ``crawl_m_s`` [m/s] that is a short one (a bicycle, by its length) or merges into its
        lane (ahead of it after the merge)? A flowing vehicle that must yield to such a one
        stops before the line; slowing is enough for any other (a car that sets off across
        its path accelerates as the release's timing bounds assume)."""
        model = self.model
        for a, rear, length, speed in occupancy:
            if a is None:
                return True
            if not model.blocks(a, link, rear, length):
                continue
            if rear == -math.inf:
                return True
            front = rear + length
            path_m = model.path_length_of_m(a)
            clear = model.clear_after_m(a, link)
            past_m = (clear + length) if clear is not None else path_m
            if (
                (0.0 < front < path_m and speed < STANDING_M_S)
                or front < model.internal_stop_at_m(a) < past_m
                or ((length < SHORT_VEHICLE_M or clear is None) and speed < crawl_m_s)
            ):
                return True
        return False

    def blocked(
        self,
        link: int | None,
        occupancy: list[Taken],
        candidate: Mover | None = None,
        margin_s: float = 0.0,
    ) -> bool:
        """Is movement ``link`` blocked by a vehicle of ``occupancy`` (an unknown movement,
        on either side, by every one)? With the ``candidate`` that would take it: not by one
        that crosses its path and, by the bounds of ``control/timing.py``, is never at the
        crossing with it (it is past ``margin_s`` before the candidate can get there, or the
        candidate is past ``margin_s`` before it can get there, while that one is not on the
        junction yet)."""
        if link is None:
            return bool(occupancy)
        model = self.model
        for a, rear, length, speed in occupancy:
            if a is None:
                return True
            if not model.blocks(a, link, rear, length):
                continue
            if candidate is not None and rear > -math.inf:
                at_b, at_a = model.crossing_at_m(link, a), model.crossing_at_m(a, link)
                clear_a, clear_b = model.clear_after_m(a, link), model.clear_after_m(link, a)
                if at_b is not None and at_a is not None and clear_a is not None and clear_b:
                    front = rear + length
                    # it clears the crossing first (not if it may wait at its internal stop
                    # before it has), at no less than its speed or the path's limit allows
                    may_wait = front < model.internal_stop_at_m(a) < clear_a + length
                    slowest = max(min(speed, MIN_SHARE_OF_LIMIT * model.box_speed_m_s(a)), 0.1)
                    first = not may_wait and (
                        clear_a - rear
                    ) / slowest + margin_s < candidate.reach_s(at_b)
                    # or it is not on the junction yet and the candidate is past first (once
                    # it is on it, SUMO makes the candidate yield to it, maybe in its path)
                    after = (
                        front <= 0.0
                        and front < at_a
                        and candidate.clear_s(clear_b) + margin_s < earliest_s(at_a - front, speed)
                    )
                    if first or after:
                        continue
            return True
        return False

    def waiting(self) -> list[str]:
        """The turn order's vehicles that have not gone yet (first to go first)."""
        if self.result is None:
            return []
        return [v for v in self.result.order if v not in self.released]
