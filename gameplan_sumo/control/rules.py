"""Release rules: may this agent go now, and if not, why (pure).

The controller walks a junction's turn order and asks each rule about each held agent
whose turn may have come; the first rule that objects decides. A rule's objection either
makes the agent *wait in line* (agents behind it whose movements conflict with its own wait
too), *wait for a gap* (in flowing traffic: it keeps its turn but holds up nobody behind it,
who may go while it waits; a ring still slows to open the gap for it), or
*stand aside* (it keeps its turn, but does not block anyone: it cannot go for a reason
behind the junction, e.g. no room on its exit lane). A new rule is a new class here
and one entry in :func:`default_rules`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from ..model.network import JunctionModel, Link
from ..model.snapshot import DEFAULT_LENGTH_M, Snapshot
from .box import BoxGuard
from .chain import ShortApproaches
from .flowing import FlowingTraffic
from .gridlock import GridlockPrevention
from .state import JunctionState, Occupant, Taken
from .timing import earliest_s, latest_s

#: A held vehicle this close to its stop line is there, for the gap it needs [m] (holds are
#: 1 m before the line).
NEAR_STOP_LINE_M = 5.0


@dataclass(frozen=True)
class Candidate:
    """A held agent whose turn may have come."""

    vehicle: str
    #: The lane it waits on.
    lane: str
    #: SUMO link index of its movement (None: unknown).
    link: int | None
    #: The lane its movement leads onto ('' if unknown).
    exit_lane: str
    #: Its lane serves its movement (False: it must still change lanes to take it).
    on_its_lane: bool = True
    #: Its distance to the junction's stop line [m], its speed [m/s] and length [m].
    to_stop_line_m: float = 0.0
    speed_m_s: float = 0.0
    length_m: float = DEFAULT_LENGTH_M
    #: The speed limit on its path through the box [m/s] and where along the path it may
    #: wait inside the box [m] (inf: not known / none).
    box_speed_m_s: float = math.inf
    stop_in_box_m: float = math.inf

    @staticmethod
    def of(
        v: str,
        i: int,
        snap: Snapshot,
        model: JunctionModel,
        move: Link | None,
        stop_line_m: dict[str, float],
    ) -> Candidate:
        """Held agent ``v`` (snapshot index ``i``) taking ``move`` at ``model``."""
        lane = snap.lane[i]
        if move is None:
            return Candidate(v, lane, None, "")
        return Candidate(
            v,
            lane,
            move.index,
            move.to_lane,
            move.from_lane == lane or model.fed_by(lane) is not None,
            stop_line_m[lane] - float(snap.lane_pos_m[i]),
            float(snap.speed_m_s[i]),
            snap.length_of(i),
            model.box_speed_m_s(move.index),
            model.internal_stop_at_m(move.index),
        )

    def reach_s(self, into_box_m: float) -> float:
        """The least time its front needs to get ``into_box_m`` [m] past the stop line [s]."""
        return earliest_s(self.to_stop_line_m + into_box_m, self.speed_m_s)

    def arrives_s(self) -> tuple[float, float]:
        """The least and the most time it may take to get near the stop line (within
        ``NEAR_STOP_LINE_M``), once let go [s]: when it can be in a gap's way."""
        d, v = max(0.0, self.to_stop_line_m - NEAR_STOP_LINE_M), self.speed_m_s
        return earliest_s(d, v), latest_s(d, v, self.length_m, self.box_speed_m_s)

    def clear_s(self, clear_at_m: float) -> float:
        """The most time its rear needs to get past ``clear_at_m`` [m] along its path beyond
        the stop line, once let go [s]; inf where it may wait at its internal stop first
        with its rear not yet past."""
        if clear_at_m + self.length_m > self.stop_in_box_m:
            return math.inf
        d = self.to_stop_line_m + clear_at_m + self.length_m
        return latest_s(d, self.speed_m_s, self.length_m, self.box_speed_m_s)


@dataclass
class ReleasePass:
    """One junction's walk down its turn order in one step."""

    state: JunctionState
    snap: Snapshot
    #: incoming lane -> its vehicles (snapshot indices)
    on_lanes: dict[str, list[int]]
    #: Let compatible movements go together (False: one vehicle at a time).
    concurrent: bool
    #: Agents ahead in the order that are still waiting (flowing ones too).
    ahead: list[Candidate] = field(default_factory=list)
    #: ...of those, the held (not flowing) ones: flowing traffic yields to them.
    held_ahead: list[int | None] = field(default_factory=list)
    #: Released vehicle -> where it is (those on the junction or leaving it; the others
    #: count as not on it yet).
    where: dict[str, Occupant] = field(default_factory=dict)
    #: A vehicle in the box lets a crossing movement go if it clears the crossing this long
    #: before the other can reach it [s].
    margin_s: float = 1.0
    #: Released vehicles queued behind a held one on their approach: they block nobody yet.
    queued: frozenset[str] = frozenset()

    def occupancy(self, lane: str) -> list[Taken]:
        """Movements taken on the junction, as seen by an agent on ``lane``."""
        return self.state.occupancy(self.where, lane, self.queued)

    @property
    def model(self) -> JunctionModel:
        return self.state.model


class ReleaseRule(Protocol):
    """One reason an agent may not go yet."""

    #: Why, as the controller reports it.
    name: str
    #: True: an objection makes the agent stand aside (keep its turn, block nobody);
    #: False: it waits in line.
    stands_aside: bool
    #: Waiting in line (not standing aside): agents behind it whose movements conflict with
    #: its own wait too (False: only flowing traffic yields to it).
    holds_up_behind: bool

    def allows(self, p: ReleasePass, c: Candidate) -> bool: ...


@dataclass(frozen=True)
class RoomBehind:
    """Don't block the box: no release into an exit lane queued back to the junction."""

    box: BoxGuard
    name: str = "no room on the exit lane"
    stands_aside: bool = True
    holds_up_behind: bool = False

    def allows(self, p: ReleasePass, c: Candidate) -> bool:
        return self.box.has_room(p.model, c.link)


@dataclass(frozen=True)
class OnItsLane:
    """Not from a lane that does not serve its movement: let go there, it would have to
    change lanes into a queue that is held, and wait on it in the open."""

    name: str = "it must change lanes to take its movement"
    stands_aside: bool = True
    holds_up_behind: bool = False

    def allows(self, p: ReleasePass, c: Candidate) -> bool:
        return c.on_its_lane


@dataclass(frozen=True)
class NoGridlock:
    """Not from outside into a gridlock's lane being dissolved, nor into a full short cycle."""

    gridlock: GridlockPrevention
    name: str = "its exit lane belongs to a gridlock or a full short cycle"
    stands_aside: bool = True
    holds_up_behind: bool = False

    def allows(self, p: ReleasePass, c: Candidate) -> bool:
        return self.gridlock.may_enter(c.lane, c.exit_lane)


@dataclass(frozen=True)
class ClearJunction:
    """Its movement conflicts with nothing on the junction (released vehicles whose rear has
    not passed where their path crosses its own and that may still meet it there, vehicles
    committed to it), nor does it hold up an agent ahead of it in the order (one whose path it
    crosses and could still be on when that one got there); one at a time: the junction is
    empty and it is first."""

    name: str = "a conflicting vehicle is on the junction or ahead in the order"
    stands_aside: bool = False
    holds_up_behind: bool = True

    def allows(self, p: ReleasePass, c: Candidate) -> bool:
        taken = p.occupancy(c.lane)
        if not p.concurrent:
            return not taken and not p.ahead
        blocked = p.state.blocked(c.link, taken, c, p.margin_s)
        return not blocked and not any(self._held_up(p.model, c, a, p.margin_s) for a in p.ahead)

    @staticmethod
    def _held_up(model: JunctionModel, c: Candidate, ahead: Candidate, margin_s: float) -> bool:
        """Would letting ``c`` go now hold up ``ahead``, a conflicting agent before it in the
        order? Not if their paths cross and ``c`` is past the crossing ``margin_s`` before
        ``ahead``, let go now, could get there."""
        if c.link is None or ahead.link is None:
            return True
        if not model.conflict(c.link, ahead.link):
            return False
        clear_c = model.clear_after_m(c.link, ahead.link)
        at_ahead = model.crossing_at_m(ahead.link, c.link)
        if clear_c is None or at_ahead is None:
            return True
        return c.clear_s(clear_c) + margin_s >= ahead.reach_s(at_ahead)


@dataclass(frozen=True)
class ClearOfFlowing:
    """No flowing vehicle (a main road's, a ring's) that may meet it is on the junction:
    waiting for one to pass is waiting for a gap in flowing traffic, and holds up nobody
    behind it (each of those is checked against the junction itself)."""

    name: str = "flowing traffic on the junction"
    stands_aside: bool = False
    holds_up_behind: bool = False

    def allows(self, p: ReleasePass, c: Candidate) -> bool:
        model = p.model
        if not p.concurrent or c.link is None or not model.flowing_lanes:
            return True
        links = model.links_by_index()
        flowing = [
            t
            for t in p.occupancy(c.lane)
            if t[0] is not None and model.flows(links[t[0]].from_lane, links[t[0]])
        ]
        return not flowing or not p.state.blocked(c.link, flowing, c, p.margin_s)


@dataclass(frozen=True)
class FlowingGap:
    """Into flowing traffic (a ring, a main road) only through a gap."""

    flowing: FlowingTraffic
    name: str = "no gap in flowing traffic"
    stands_aside: bool = False
    #: Waiting for a gap holds up nobody behind it (measured on the real networks: a turn
    #: waiting for a gap in the main road held up the whole minor road); a ring still opens
    #: a gap for it.
    holds_up_behind: bool = False

    def allows(self, p: ReleasePass, c: Candidate) -> bool:
        return self.flowing.gap_is_open(p.model, p.snap, c.link, p.on_lanes, c.arrives_s(), c)


@dataclass(frozen=True)
class WayThrough:
    """Onto another junction's approach too short to stop on only when its way through
    there is clear too (it could not stop in between)."""

    chain: ShortApproaches
    name: str = "its way through the next junction is not clear"
    stands_aside: bool = False
    holds_up_behind: bool = True

    def allows(self, p: ReleasePass, c: Candidate) -> bool:
        return self.chain.path_clear(p.model.id, c.link)


def default_rules(
    box: BoxGuard, gridlock: GridlockPrevention, flowing: FlowingTraffic, chain: ShortApproaches
) -> tuple[ReleaseRule, ...]:
    """The controller's rules, those that make an agent stand aside first."""
    return (
        OnItsLane(),
        RoomBehind(box),
        NoGridlock(gridlock),
        ClearOfFlowing(),
        ClearJunction(),
        FlowingGap(flowing),
        WayThrough(chain),
    )


def objection(rules: tuple[ReleaseRule, ...], p: ReleasePass, c: Candidate) -> ReleaseRule | None:
    """The first rule that does not let ``c`` go now (None: it may go)."""
    for rule in rules:
        if not rule.allows(p, c):
            return rule
    return None
