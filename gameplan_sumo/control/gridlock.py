"""Gridlock across junctions: short cycles of lanes kept from filling up, longer waits-for
cycles found while they form and dissolved (pure).

*Short cycles* (:class:`CycleReserve`): the lanes around a block, or a small roundabout's
ring, form cycles of at most ``MAX_RESERVED_CYCLE`` lanes, known from the network (U-turns
left out). A cycle
whose lanes are all full, each lead waiting for the next lane, can never move again. So a
vehicle from outside may enter a lane of such a cycle only while the cycle keeps room for
``reserve`` more vehicles after it: with a free place a full cycle still turns, and its
vehicles reach their exits. Moves within the cycle are never held back by this.

*Any cycle* (:class:`GridlockGuard`): a lane *waits for* the next when its lead vehicle is held back by don't-block-the-box: the exit
lane it needs, an approach of the next controlled junction, is queued back to its start. A
cycle of such lanes (a block's four sides, each lead turning into the next) is a gridlock
forming: every queue waits for the next one's, so no single junction can clear it, and every
vehicle let into one of its lanes from outside makes it worse. Lanes, not junctions: two
neighbouring junctions whose queues run into each other in opposite directions only wait for
each other through a U-turn.

While a cycle stands, and for ``clear_s`` after its last sighting, the controller dissolves it:

- *no entries*: a vehicle from outside the cycle is not let into a lane of the cycle (it keeps
  its turn; others may go meanwhile), so room that opens on the cycle's lanes goes to the
  vehicles already in it;
- *exits first*: a vehicle on a lane of the cycle whose way leads out of it goes ahead of the
  auction order at its junction (when nothing conflicting is on the junction), so the cycle
  empties instead of circulating.

Both override the auction only on the few lanes of a cycle and only while it lasts; each
cycle found is one :class:`~gameplan_sumo.control.events.GridlockFound`.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from dataclasses import dataclass, field

from ..model.network import JunctionModel
from ..model.snapshot import Snapshot
from .events import GridlockFound
from .settings import ControlConfig

#: A vehicle's share of a queue: SUMO's default car (5 m) and its minGap (2.5 m) [m].
QUEUE_SPACE_M = 7.5
#: Cycles of up to this many lanes keep a reserve (a block's four sides, a 6-arm ring).
MAX_RESERVED_CYCLE = 6


def cycles(waits_for: Iterable[tuple[Hashable, Hashable]]) -> list[set]:
    """The groups of nodes that wait for each other in a cycle (strongly connected components
    of the waits-for graph that hold a cycle), from ``(waiting, waited for)`` pairs."""
    import networkx as nx  # not imported for a validate or --help

    graph = nx.DiGraph()
    graph.add_edges_from(waits_for)
    return [
        c
        for c in nx.strongly_connected_components(graph)
        if len(c) > 1 or any(graph.has_edge(n, n) for n in c)
    ]


def short_cycles(successors: dict[str, list[str]], max_lanes: int) -> list[tuple[str, ...]]:
    """Every simple cycle of at most ``max_lanes`` lanes in the lane graph ``successors``
    (lane -> lanes a movement leads onto), each once, starting at its smallest lane."""
    rank = {lane: k for k, lane in enumerate(sorted(successors))}
    out = []
    for start, first in rank.items():
        stack = [(start, (start,))]
        while stack:
            lane, path = stack.pop()
            for nxt in successors.get(lane, ()):
                if nxt == start:
                    out.append(path)
                elif len(path) < max_lanes and rank.get(nxt, -1) > first and nxt not in path:
                    stack.append((nxt, (*path, nxt)))
    return out


class CycleReserve:
    """Keeps short cycles of lanes from filling up: entries from outside need room for
    ``reserve`` more vehicles in every short cycle the entered lane belongs to."""

    def __init__(
        self,
        moves: Iterable[tuple[str, str, str]],
        lane_length_m: dict[str, float],
        reserve: int = 1,
    ) -> None:
        """``moves``: (from lane, via lane, to lane) of every controlled movement between
        lanes in ``lane_length_m`` (the approaches of controlled junctions) [m]."""
        moves = [m for m in moves if m[0] in lane_length_m and m[2] in lane_length_m]
        successors: dict[str, list[str]] = {}
        for a, _, b in moves:
            successors.setdefault(a, []).append(b)
        self.reserve = reserve
        self.cycles = [frozenset(c) for c in short_cycles(successors, MAX_RESERVED_CYCLE)]
        #: cycle -> how many queued vehicles its lanes hold
        self.capacity = [
            sum(max(1, int(lane_length_m[lane] // QUEUE_SPACE_M)) for lane in c)
            for c in self.cycles
        ]
        self._of_lane: dict[str, list[int]] = {}
        for k, c in enumerate(self.cycles):
            for lane in c:
                self._of_lane.setdefault(lane, []).append(k)
        #: internal lane of a movement onto a cycle's lane -> that lane
        self._via_to = {via: b for _, via, b in moves if b in self._of_lane}
        self._count: dict[str, int] = {}
        #: vehicle let go onto a cycle's lane, not on it yet -> (the lane it left, that lane)
        self._entering: dict[str, tuple[str, str]] = {}

    def observe(self, snap: Snapshot) -> None:
        """Count the vehicles on each lane of a short cycle, with those let go onto it that
        are still on their approach or crossing the junction."""
        lanes, via, entering = self._of_lane, self._via_to, self._entering
        count: dict[str, int] = {}
        still: dict[str, tuple[str, str]] = {}
        for v, lane in zip(snap.ids, snap.lane, strict=True):
            move = entering.get(v) if entering else None
            if move is not None and (lane == move[0] or lane[:1] == ":"):
                still[v] = move
                onto: str | None = move[1]
            else:
                onto = lane if lane in lanes else via.get(lane)
            if onto is not None:
                count[onto] = count.get(onto, 0) + 1
        self._count, self._entering = count, still

    def admits(self, from_lane: str, exit_lane: str) -> bool:
        """May a vehicle on ``from_lane`` go onto ``exit_lane`` (moves within a cycle: yes)?"""
        count = self._count
        for k in self._of_lane.get(exit_lane, ()):
            cycle = self.cycles[k]
            if from_lane in cycle:
                continue
            if self.capacity[k] - sum(count.get(lane, 0) for lane in cycle) < 1 + self.reserve:
                return False
        return True

    def note_entry(self, vehicle: str, from_lane: str, exit_lane: str) -> None:
        """``vehicle`` on ``from_lane`` was let go onto ``exit_lane``: it counts there from now."""
        if exit_lane in self._of_lane:
            self._count[exit_lane] = self._count.get(exit_lane, 0) + 1
            self._entering[vehicle] = (from_lane, exit_lane)


@dataclass
class GridlockGuard:
    """Collects which lanes wait for which in one step (:meth:`note_queued`), finds the
    cycles at the start of the next (:meth:`update`) and tells the release logic what to do."""

    #: incoming lane of a controlled junction -> that junction
    lane_junction: dict[str, str]
    #: The guard stays on a cycle's lanes this long after the cycle was last seen [s].
    clear_s: float = 20.0
    found: list[GridlockFound] = field(default_factory=list)

    def __post_init__(self) -> None:
        #: (lane of a waiting lead, the filling exit lane it waits for) noted this step
        self._queued: set[tuple[str, str]] = set()
        #: lane of a standing or recent cycle -> when the cycle was last seen on it [s]
        self._lanes: dict[str, float] = {}

    def note_queued(self, from_lane: str, exit_lane: str) -> None:
        """The lead on ``from_lane`` waits to go onto ``exit_lane``, which is filling up."""
        if exit_lane in self.lane_junction:
            self._queued.add((from_lane, exit_lane))

    def update(self, now_s: float) -> None:
        """Find the cycles among the waits noted since the last update; forget cycles not
        seen for ``clear_s``."""
        queued, self._queued = self._queued, set()
        if queued:
            for lanes in cycles(queued):
                if not lanes.issubset(self._lanes):
                    junctions = sorted({self.lane_junction.get(lane, "") for lane in lanes})
                    self.found.append(GridlockFound(now_s, tuple(junctions), tuple(sorted(lanes))))
                self._lanes.update(dict.fromkeys(lanes, now_s))
        if self._lanes:
            self._lanes = {k: t for k, t in self._lanes.items() if now_s - t < self.clear_s}

    @property
    def active(self) -> bool:
        """Is any cycle being dissolved?"""
        return bool(self._lanes)

    def admits(self, from_lane: str, exit_lane: str) -> bool:
        """May a vehicle on ``from_lane`` go onto ``exit_lane``? Not from outside into a cycle."""
        return exit_lane not in self._lanes or from_lane in self._lanes

    def leaves(self, from_lane: str, exit_lane: str) -> bool:
        """Does this movement take a vehicle out of a cycle (it goes first)?"""
        return from_lane in self._lanes and exit_lane not in self._lanes


class GridlockPrevention:
    """Both measures as the controller uses them (either may be switched off: see
    ``control.cycle_reserve_veh`` and ``control.gridlock_clear_s``)."""

    def __init__(
        self,
        junctions: Iterable[JunctionModel],
        lane_junction: dict[str, tuple[str, float]],
        settings: ControlConfig,
        found: list[GridlockFound],
    ) -> None:
        """``lane_junction``: approach lane -> (its junction, distance to its stop line [m])."""
        # a cycle through a U-turn (a short two-way street turned at both ends) is no
        # standing risk; reserving it would hold back the street's ordinary traffic
        moves = [
            (k.from_lane, k.via_lane, k.to_lane)
            for j in junctions
            for k in j.links
            if k.direction.lower() != "t"
        ]
        ends = {lane: end for lane, (_, end) in lane_junction.items()}
        reserve = CycleReserve(moves, ends, settings.cycle_reserve_veh)
        #: None when switched off or when the network has no short cycle (nothing to count)
        self.reserve = reserve if settings.cycle_reserve_veh > 0 and reserve.cycles else None
        self.guard = (
            GridlockGuard(
                {lane: jid for lane, (jid, _) in lane_junction.items()},
                settings.gridlock_clear_s,
                found,
            )
            if settings.gridlock_clear_s > 0
            else None
        )

    def observe(self, snap: Snapshot) -> None:
        """Start of a step: cycles found in the last one, places taken on short cycles."""
        if self.guard is not None:
            self.guard.update(snap.time_s)
        if self.reserve is not None:
            self.reserve.observe(snap)

    @property
    def dissolving(self) -> bool:
        """Is a waits-for cycle being dissolved (exits from it go first)?"""
        return self.guard is not None and self.guard.active

    def leaves(self, from_lane: str, exit_lane: str) -> bool:
        return self.guard is not None and self.guard.leaves(from_lane, exit_lane)

    def note_queued(self, from_lane: str, exit_lane: str) -> None:
        if self.guard is not None:
            self.guard.note_queued(from_lane, exit_lane)

    def may_enter(self, from_lane: str, exit_lane: str) -> bool:
        """Not from outside into a cycle being dissolved, nor into a nearly full short cycle."""
        if self.guard is not None and not self.guard.admits(from_lane, exit_lane):
            return False
        return self.reserve is None or self.reserve.admits(from_lane, exit_lane)

    def note_entry(self, vehicle: str, from_lane: str, exit_lane: str) -> None:
        if self.reserve is not None:
            self.reserve.note_entry(vehicle, from_lane, exit_lane)
