"""Gridlock across junctions: waits-for cycles of lanes, found while they form and dissolved
(pure).

A lane *waits for* the next when its lead vehicle is held back by don't-block-the-box: the exit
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

import networkx as nx

from .events import GridlockFound


def cycles(waits_for: Iterable[tuple[Hashable, Hashable]]) -> list[set]:
    """The groups of nodes that wait for each other in a cycle (strongly connected components
    of the waits-for graph that hold a cycle), from ``(waiting, waited for)`` pairs."""
    graph = nx.DiGraph()
    graph.add_edges_from(waits_for)
    return [
        c
        for c in nx.strongly_connected_components(graph)
        if len(c) > 1 or any(graph.has_edge(n, n) for n in c)
    ]


@dataclass
class GridlockGuard:
    """Collects which lanes wait for which in one step (:meth:`note_blocked`), finds the
    cycles at the start of the next (:meth:`update`) and tells the release logic what to do."""

    #: incoming lane of a controlled junction -> that junction
    lane_junction: dict[str, str]
    #: The guard stays on a cycle's lanes this long after the cycle was last seen [s].
    clear_s: float = 20.0
    found: list[GridlockFound] = field(default_factory=list)

    def __post_init__(self) -> None:
        #: (lane of a waiting lead, the exit lane it waits for) noted this step
        self._blocked: set[tuple[str, str]] = set()
        #: lane of a standing or recent cycle -> when the cycle was last seen on it [s]
        self._lanes: dict[str, float] = {}

    def note_blocked(self, from_lane: str, exit_lane: str) -> None:
        """The lead on ``from_lane`` cannot go: ``exit_lane`` has no room at its start."""
        if exit_lane in self.lane_junction:
            self._blocked.add((from_lane, exit_lane))

    def update(self, now_s: float) -> None:
        """Find the cycles among the waits noted since the last update; forget cycles not
        seen for ``clear_s``."""
        blocked, self._blocked = self._blocked, set()
        if blocked:
            for lanes in cycles(blocked):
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
