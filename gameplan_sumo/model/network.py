"""The network as the pure layers see it: junctions, their movements and conflicts, routes.

Plain data, read once from a ``.net.xml`` by the SUMO adapter (``gameplan_sumo.sumo.netread``),
so that the controller, the deadlock detector and the profiles never touch sumolib or SUMO.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import networkx as nx

#: An incoming lane shorter than this is too short to stop a vehicle on reliably: holds go
#: onto the lanes that feed it [m] (about the braking distance from 50 km/h).
MIN_APPROACH_M = 30.0


@dataclass(frozen=True)
class Lane:
    """A lane of a normal edge, as SUMO names it: ``<edge>_<index>``."""

    id: str
    edge: str
    index: int

    @staticmethod
    @functools.cache
    def of(lane_id: str) -> Lane:
        """The lane with SUMO id ``lane_id`` (parsed once per id)."""
        edge, index = lane_id.rsplit("_", 1)
        return Lane(lane_id, edge, int(index))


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
class Feeder:
    """A lane before a short approach: holds for the junction are placed at its end."""

    lane: str
    #: The short incoming lane it leads onto.
    feeds: str
    #: Its own length [m].
    length_m: float
    #: Distance from its end to the junction's stop line (the short lane's length) [m].
    beyond_m: float
    #: The node between the feeder and the short lane (its internal lanes are in transit).
    via_node: str = ""


@dataclass(frozen=True)
class Upstream:
    """A lane before an incoming lane, watched for traffic on its way (within
    ``UPSTREAM_LOOK_M``): a vehicle on it reaches the junction's stop line after ``beyond_m``
    more than its own distance to the lane's end."""

    lane: str
    #: The incoming lane of the junction this lane leads to.
    toward: str
    #: The edge a vehicle on this lane takes next on its way there.
    next_edge: str
    #: Its own length [m] (0 for an internal lane of another junction: counted at its end).
    length_m: float
    #: Distance from its end to the junction's stop line [m].
    beyond_m: float


#: A crossing path is clear this far behind the crossing point [m] (half a car's width and
#: a safety margin).
CLEAR_MARGIN_M = 2.0

#: How far upstream of a flowing lane's stop line traffic is watched for gaps [m]
#: (3 s at 130 km/h).
UPSTREAM_LOOK_M = 110.0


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
    #: Lanes that lead onto an incoming lane too short to stop on: vehicles there are
    #: approaching this junction and are held at the feeder's end (see :class:`Feeder`).
    feeders: tuple[Feeder, ...] = ()
    #: Incoming lanes of the major road at a priority junction (their edges have a link of
    #: state ``M``): with ``control.priority: flow`` they flow like a ring and are not held.
    major_lanes: frozenset[str] = frozenset()
    #: Lanes before the flowing and major lanes, watched for traffic on its way.
    upstream: tuple[Upstream, ...] = ()
    #: The internal lanes of each movement's path through the box: (internal lane, link
    #: index, distance of its start from the path's start [m]); empty when not known.
    path_offsets: tuple[tuple[str, int, float], ...] = ()
    #: (link index, length of its path through the box [m]).
    path_length_m: tuple[tuple[int, float], ...] = ()
    #: (a, b, distance along a's path [m]) for paths that cross: where a vehicle on a starts
    #: to block b (its front there touches a vehicle on b). Other conflicting pairs (merges):
    #: a vehicle blocks until its front has left the box.
    crossing_m: tuple[tuple[int, int, float], ...] = ()
    #: (a, b, distance along a's path [m]): where a's rear no longer blocks b (not given: the
    #: crossing point of ``crossing_m`` and ``CLEAR_MARGIN_M``).
    crossing_clear_m: tuple[tuple[int, int, float], ...] = ()
    #: (link index, the lowest speed limit on its path through the box [m/s]).
    path_speed_m_s: tuple[tuple[int, float], ...] = ()
    #: (link index, distance along its path [m]) where a vehicle may wait inside the box (an
    #: internal junction: a turn waiting for oncoming traffic), its front at that point.
    internal_stop_m: tuple[tuple[int, float], ...] = ()

    def link_for(self, lane: str, next_edge: str) -> Link | None:
        """The movement of a vehicle on ``lane`` heading for ``next_edge``: the link from its
        lane if there is one, else the first link of its edge that leads there."""
        key = (lane, next_edge)
        cache = self._link_cache
        if key not in cache:
            cache[key] = self._find_link(lane, next_edge)
        return cache[key]

    @functools.cached_property
    def _link_cache(self) -> dict[tuple[str, str], Link | None]:
        return {}

    def movement(self, lane: str, next_edge: str, after_next_edge: str = "") -> Link | None:
        """The movement of a vehicle on ``lane`` whose route goes on to ``next_edge`` and then
        ``after_next_edge``: on an incoming lane, :meth:`link_for`; on a feeder, the movement
        from the short approach it feeds (None when unknown, or when the vehicle does not
        take that approach)."""
        fed = self._feeds.get(lane)
        if fed is None:
            return self.link_for(lane, next_edge)
        if next_edge != Lane.of(fed[0]).edge:
            return None
        # the lanes it feeds, the one with a movement of its own onto the edge first (a
        # feeder lane may feed two: fkk_in's 737320747#4_3 feeds _3 and _4, and only _3 goes
        # on; the edge's first movement, from _1, was taken for it)
        exact = (k for k in self.links if k.from_lane in fed and k.to_edge == after_next_edge)
        return next(exact, None) or self.link_for(fed[0], after_next_edge)

    def fed_by(self, lane: str) -> str | None:
        """The (first) short approach lane that feeder ``lane`` leads onto (None: not a
        feeder here)."""
        fed = self._feeds.get(lane)
        return fed[0] if fed else None

    def feeds(self, lane: str) -> tuple[str, ...]:
        """Every approach lane feeder ``lane`` leads onto (none: not a feeder here)."""
        return self._feeds.get(lane, ())

    @functools.cached_property
    def _feeds(self) -> dict[str, tuple[str, ...]]:
        """feeder lane -> the approach lanes it leads onto, in the network's order."""
        out: dict[str, tuple[str, ...]] = {}
        for f in self.feeders:
            out[f.lane] = (*out.get(f.lane, ()), f.feeds)
        return out

    def _find_link(self, lane: str, next_edge: str) -> Link | None:
        edge = _edge_of(lane)
        fallback = None
        for link in self.links:
            if link.to_edge != next_edge:
                continue
            if link.from_lane == lane:
                return link
            if fallback is None and _edge_of(link.from_lane) == edge:
                fallback = link
        return fallback

    def links_by_index(self) -> dict[int, Link]:
        """SUMO link index -> movement."""
        return self._links_by_index

    @functools.cached_property
    def _links_by_index(self) -> dict[int, Link]:
        return {link.index: link for link in self.links}

    def conflict(self, a: int, b: int) -> bool:
        """Do links ``a`` and ``b`` conflict (cross or merge)? A link never conflicts with itself
        here: two vehicles on one movement follow each other."""
        return (a, b) in self.foes

    def rear_progress_m(self, link: int, lane: str, lane_pos_m: float, length_m: float) -> float:
        """How far along movement ``link``'s path through the box the rear of a vehicle on
        ``lane`` at ``lane_pos_m`` is [m]; ``-inf`` when not known (not on its path yet, or
        no geometry): then it blocks every conflicting movement."""
        on_path = self._path_lanes.get(lane)
        if on_path is not None and on_path[0] == link:
            return on_path[1] + lane_pos_m - length_m
        total = self._path_length.get(link)
        if total is not None and lane == self._links_by_index[link].to_lane:
            return total + lane_pos_m - length_m
        return -math.inf

    def flows(self, lane: str, link: Link | None) -> bool:
        """Is a vehicle on ``lane`` taking movement ``link`` flowing traffic (never held)?
        On a major road only on a major movement: one that yields there (a left or U-turn of
        state ``m``) is held like the minor roads."""
        if lane not in self.flowing_lanes:
            return False
        return lane not in self.major_lanes or link is None or link.state == "M"

    def path_link(self, lane: str) -> int | None:
        """The movement whose path through the box ``lane`` (an internal lane) is on."""
        hit = self._path_lanes.get(lane)
        return hit[0] if hit else None

    def blocks(self, a: int, b: int, rear_progress_m: float, length_m: float) -> bool:
        """Does a vehicle of ``length_m`` [m] on movement ``a`` whose rear is
        ``rear_progress_m`` along its path still block movement ``b``? Where the paths cross:
        until its rear has passed the crossing; otherwise (a merge, or no geometry): until its
        front has left the box."""
        if (a, b) not in self.foes:
            return False
        clear = self.clear_after_m(a, b)
        if clear is not None:
            return rear_progress_m < clear
        return rear_progress_m + length_m < self._path_length.get(a, math.inf)

    def crossing_at_m(self, a: int, b: int) -> float | None:
        """How far along movement ``a``'s path it crosses ``b``'s [m] (None: they do not
        cross, e.g. they merge, or no geometry)."""
        return self._crossing.get((a, b))

    def clear_after_m(self, a: int, b: int) -> float | None:
        """How far along ``a``'s path a vehicle's rear must be to no longer block ``b`` [m]
        (None: they do not cross)."""
        at = self._crossing.get((a, b))
        if at is None:
            return None
        clear = self._crossing_clear.get((a, b), at + CLEAR_MARGIN_M)
        return min(self._path_length.get(a, math.inf), clear)

    def path_length_of_m(self, link: int | None) -> float:
        """The length of movement ``link``'s path through the box [m] (inf: not known)."""
        return math.inf if link is None else self._path_length.get(link, math.inf)

    def box_speed_m_s(self, link: int | None) -> float:
        """The lowest speed limit on movement ``link``'s path through the box [m/s] (inf:
        not known)."""
        return math.inf if link is None else self._path_speed.get(link, math.inf)

    def internal_stop_at_m(self, link: int | None) -> float:
        """How far along movement ``link``'s path a vehicle may wait inside the box [m] (inf:
        it has no internal stop, or not known)."""
        return math.inf if link is None else self._internal_stop.get(link, math.inf)

    @functools.cached_property
    def _crossing_clear(self) -> dict[tuple[int, int], float]:
        return {(a, b): at for a, b, at in self.crossing_clear_m}

    @functools.cached_property
    def _path_speed(self) -> dict[int, float]:
        return dict(self.path_speed_m_s)

    @functools.cached_property
    def _internal_stop(self) -> dict[int, float]:
        return dict(self.internal_stop_m)

    @functools.cached_property
    def _path_lanes(self) -> dict[str, tuple[int, float]]:
        return {lane: (link, at) for lane, link, at in self.path_offsets}

    @functools.cached_property
    def _path_length(self) -> dict[int, float]:
        return dict(self.path_length_m)

    @functools.cached_property
    def _crossing(self) -> dict[tuple[int, int], float]:
        return {(a, b): at for a, b, at in self.crossing_m}

    def conflicts_with_any(self, link: int | None, others: Iterable[int | None]) -> bool:
        """Does movement ``link`` conflict with any of ``others``? An unknown movement (None),
        on either side, is assumed to conflict with everything."""
        if link is None:
            return any(True for _ in others)
        foes = self.foes
        return any(o is None or (link, o) in foes for o in others)


@dataclass(frozen=True)
class NetworkModel:
    """What the project needs of a network: controlled junctions, the passenger-car road
    graph, and source / sink edges for demand."""

    path: Path
    #: The junctions under control.
    junctions: dict[str, JunctionModel]
    #: Edges where traffic enters: nothing but a turnaround leads into them (every edge of
    #: a network without such a fringe).
    source_edges: tuple[str, ...]
    #: Edges where traffic leaves: they lead nowhere but back (likewise).
    sink_edges: tuple[str, ...]
    #: Normal edge -> the edges a passenger car may drive onto from it (lane permissions
    #: respected on both sides of each connection).
    successors: dict[str, tuple[str, ...]]
    #: Length of every normal edge [m].
    edge_length_m: dict[str, float]
    normal_edges: tuple[str, ...]
    #: Speed limit of every normal lane [m/s] (map data, not vehicle ground truth).
    lane_speed_m_s: dict[str, float]
    #: Junctions with two or more incoming edges that are not under control, and why.
    skipped_junctions: dict[str, str] = field(default_factory=dict)

    @functools.cached_property
    def _graph(self) -> nx.DiGraph:
        import networkx as nx  # only routes need it: not imported for a validate or --help

        graph = nx.DiGraph()
        graph.add_nodes_from(self.successors)
        for edge, nexts in self.successors.items():
            for nxt in nexts:
                graph.add_edge(edge, nxt, length=self.edge_length_m[nxt])
        return graph

    @functools.cached_property
    def _route_cache(self) -> dict[str, dict[str, tuple[str, ...]]]:
        return {}

    def routes_from(self, source: str) -> dict[str, tuple[str, ...]]:
        """Shortest route (by length) from ``source`` to every sink it can reach."""
        found = self._route_cache.get(source)
        if found is None:
            import networkx as nx

            paths = nx.single_source_dijkstra_path(self._graph, source, weight="length")
            found = self._route_cache[source] = {
                sink: tuple(paths[sink])
                for sink in self.sink_edges
                if sink in paths and sink != source
            }
        return found

    def route(self, source: str, sink: str) -> tuple[str, ...] | None:
        """Shortest route (edge ids) from ``source`` to ``sink``, or None if none."""
        return self.routes_from(source).get(sink)


def _edge_of(lane_id: str) -> str:
    return Lane.of(lane_id).edge


def internal_lane_junction(lane_id: str) -> str | None:
    """Junction id of an internal lane ``:J_<link>_<lane>``, or None for a normal lane."""
    if not lane_id.startswith(":"):
        return None
    return lane_id[1:].rsplit("_", 2)[0]
