"""Gridlock across junctions: waits-for cycles, found while they form and dissolved (pure).

Junction J *waits for* K when an agent at J is held back by don't-block-the-box: its exit lane
is an approach of K whose queue reaches back to the lane's start. A cycle J -> K -> ... -> J
is a gridlock forming: each junction's queue waits for the next one's, so no single junction
can clear it, and every vehicle let into one of the cycle's lanes from outside makes it worse.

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

from collections.abc import Iterable
from dataclasses import dataclass, field

import networkx as nx

from .events import GridlockFound


def junctions_in_cycles(waits_for: Iterable[tuple[str, str]]) -> list[set[str]]:
    """The groups of junctions that wait for each other in a cycle (strongly connected
    components of the waits-for graph with a cycle), from ``(waiting, waited for)`` pairs."""
    graph = nx.DiGraph()
    graph.add_edges_from(waits_for)
    return [
        c
        for c in nx.strongly_connected_components(graph)
        if len(c) > 1 or any(graph.has_edge(j, j) for j in c)
    ]


@dataclass
class GridlockGuard:
    """Collects who waits for whom in one step (:meth:`note_blocked`), finds the cycles at
    the start of the next (:meth:`update`) and tells the release logic what to do."""

    #: incoming lane of a controlled junction -> that junction
    lane_junction: dict[str, str]
    #: The guard stays on a cycle's lanes this long after the cycle was last seen [s].
    clear_s: float = 20.0
    found: list[GridlockFound] = field(default_factory=list)

    def __post_init__(self) -> None:
        #: (waiting junction, waited-for junction) -> the queued lanes between them, this step
        self._blocked: dict[tuple[str, str], set[str]] = {}
        #: lane of a standing or recent cycle -> when the cycle was last seen on it [s]
        self._lanes: dict[str, float] = {}

    def note_blocked(self, junction: str, exit_lane: str) -> None:
        """An agent at ``junction`` cannot go: ``exit_lane`` has no room at its start."""
        ahead = self.lane_junction.get(exit_lane)
        if ahead is not None:
            self._blocked.setdefault((junction, ahead), set()).add(exit_lane)

    def update(self, now_s: float) -> None:
        """Find the cycles among the waits noted since the last update; forget cycles not
        seen for ``clear_s``."""
        blocked, self._blocked = self._blocked, {}
        if blocked:
            for group in junctions_in_cycles(blocked):
                lanes = {
                    lane
                    for (a, b), queued in blocked.items()
                    if a in group and b in group
                    for lane in queued
                }
                if not lanes.issubset(self._lanes):
                    self.found.append(
                        GridlockFound(now_s, tuple(sorted(group)), tuple(sorted(lanes)))
                    )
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
