"""The network as the pure layers see it: junctions, their movements and conflicts, routes.

Plain data, read once from a ``.net.xml`` by the SUMO adapter (``gameplan_sumo.sumo.netread``),
so that the controller, the deadlock detector and the profiles never touch sumolib or SUMO.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Link:
    """One movement through a junction: from an incoming lane onto an outgoing edge."""

    index: int  # SUMO's link index at the junction
    from_lane: str
    to_edge: str
    to_lane: str
    via_lane: str  # first internal lane
    direction: str  # s, l, r, t, ...
    state: str  # SUMO's link state: M major, m minor, = equal, Z zipper, ...


@dataclass(frozen=True)
class JunctionModel:
    """One junction: incoming lanes (lengths [m]), outgoing edges, movements and their conflicts."""

    id: str
    node_type: str
    incoming_lanes: tuple[str, ...]
    incoming_lane_length_m: tuple[float, ...]
    outgoing_edges: tuple[str, ...]
    links: tuple[Link, ...] = ()
    #: Pairs of link indices that conflict (SUMO's junction foe matrix), both orders.
    foes: frozenset[tuple[int, int]] = frozenset()
    #: Incoming lanes whose traffic must not be stopped (a roundabout's ring, a highway's
    #: main road): they yield by slowing down.
    flowing_lanes: frozenset[str] = frozenset()

    def link_for(self, lane: str, next_edge: str) -> Link | None:
        """The movement of a vehicle on ``lane`` heading for ``next_edge``: the link from its
        lane if there is one, else the first link of its edge that leads there."""
        edge = lane.rsplit("_", 1)[0]
        fallback = None
        for link in self.links:
            if link.to_edge != next_edge:
                continue
            if link.from_lane == lane:
                return link
            if fallback is None and link.from_lane.rsplit("_", 1)[0] == edge:
                fallback = link
        return fallback

    def conflict(self, a: int, b: int) -> bool:
        """Do links ``a`` and ``b`` conflict (cross or merge)? A link never conflicts with itself
        here: two vehicles on one movement follow each other."""
        return (a, b) in self.foes


@dataclass(frozen=True)
class NetworkModel:
    """What the project needs of a network: junctions, and source / sink edges for demand."""

    path: Path
    junctions: dict[str, JunctionModel]
    #: Edges where traffic enters: no edge leads into them.
    source_edges: tuple[str, ...]
    #: Edges where traffic leaves: they lead nowhere.
    sink_edges: tuple[str, ...]
    #: Shortest route (edge ids) for every reachable (source, sink) pair.
    routes: dict[tuple[str, str], tuple[str, ...]]
    normal_edges: tuple[str, ...]
    #: Speed limit of every normal lane [m/s] (map data, not vehicle ground truth).
    lane_speed_m_s: dict[str, float]


def internal_lane_junction(lane_id: str) -> str | None:
    """Junction id of an internal lane ``:J_<link>_<lane>``, or None for a normal lane."""
    if not lane_id.startswith(":"):
        return None
    return lane_id[1:].rsplit("_", 2)[0]
