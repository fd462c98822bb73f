"""Junctions of a SUMO network, read once with sumolib, and the paper's active agents.

A :class:`JunctionModel` is plain data (ids, lane lengths) so that the pure parts of the
project (deadlock detection, later the auctions) never touch sumolib or SUMO.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .observation import Snapshot
from .scenario import ScenarioError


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


def _is_flowing(edge, node, ring_edges: set[str]) -> bool:
    """Traffic that yields by slowing, never by stopping: a roundabout's ring, and at a zipper
    the incoming edge of highest priority (the main road)."""
    if edge.getID() in ring_edges:
        return True
    if node.getType() == "zipper":
        return edge.getPriority() == max(e.getPriority() for e in node.getIncoming())
    return False


def read_sumo_net(path: Path):
    """Read a ``.net.xml`` with sumolib; a missing or corrupt file is a ScenarioError."""
    import sumolib  # imported here: the pure core does not need it

    try:
        return sumolib.net.readNet(str(path), withInternal=False)
    except Exception as exc:  # sumolib raises SAX, Value and Key errors on bad files
        raise ScenarioError(f"network: cannot read {path}: {exc}") from None


def load_network_model(path: Path, junction_ids: list[str] | str = "auto") -> NetworkModel:
    """Junction, source/sink and route model of the network at ``path``.

    ``junction_ids="auto"`` selects every node with at least two incoming edges.
    """
    net = read_sumo_net(path)
    nodes = {n.getID(): n for n in net.getNodes()}
    if junction_ids == "auto":
        wanted = sorted(i for i, n in nodes.items() if len(n.getIncoming()) >= 2)
        if not wanted:
            raise ScenarioError(f"network: {path} has no junction with two or more incoming edges")
    else:
        missing = [j for j in junction_ids if j not in nodes]
        if missing:
            raise ScenarioError(
                f"junctions: network {path.name} has no junction {missing[0]!r}"
                f" (it has {len(nodes)} nodes, e.g. {', '.join(sorted(nodes)[:6])})"
            )
        wanted = list(junction_ids)
    ring_edges = {str(e) for r in net.getRoundabouts() for e in r.getEdges()}
    junctions = {}
    for jid in wanted:
        node = nodes[jid]
        lanes = [lane for e in node.getIncoming() for lane in e.getLanes()]
        links = tuple(
            Link(
                c.getJunctionIndex(),
                c.getFromLane().getID(),
                c.getTo().getID(),
                c.getToLane().getID(),
                c.getViaLaneID() or "",
                c.getDirection(),
                c.getState(),
            )
            for c in node.getConnections()
            if c.getJunctionIndex() >= 0
        )
        foes = frozenset(
            (a.index, b.index)
            for a in links
            for b in links
            if a.index != b.index
            and (node.areFoes(a.index, b.index) or node.areFoes(b.index, a.index))
        )
        junctions[jid] = JunctionModel(
            id=jid,
            node_type=node.getType(),
            incoming_lanes=tuple(lane.getID() for lane in lanes),
            incoming_lane_length_m=tuple(float(lane.getLength()) for lane in lanes),
            outgoing_edges=tuple(e.getID() for e in node.getOutgoing()),
            links=links,
            foes=foes,
            flowing_lanes=frozenset(
                lane.getID() for lane in lanes if _is_flowing(lane.getEdge(), node, ring_edges)
            ),
        )
    edges = [e for e in net.getEdges() if e.getFunction() == "" and e.allows("passenger")]
    sources = tuple(e.getID() for e in edges if not e.getIncoming())
    sinks = tuple(e.getID() for e in edges if not e.getOutgoing())
    routes = {}
    for src in sources:
        for dst in sinks:
            path_edges, _cost = net.getShortestPath(net.getEdge(src), net.getEdge(dst))
            if path_edges:
                routes[(src, dst)] = tuple(e.getID() for e in path_edges)
    return NetworkModel(
        path=path,
        junctions=junctions,
        source_edges=sources,
        sink_edges=sinks,
        routes=routes,
        normal_edges=tuple(e.getID() for e in edges),
        lane_speed_m_s={ln.getID(): float(ln.getSpeed()) for e in edges for ln in e.getLanes()},
    )


def internal_lane_junction(lane_id: str) -> str | None:
    """Junction id of an internal lane ``:J_<link>_<lane>``, or None for a normal lane."""
    if not lane_id.startswith(":"):
        return None
    return lane_id[1:].rsplit("_", 2)[0]


class ActiveAgentIndex:
    """Finds the paper's active agents at many junctions in one pass over a snapshot.

    Active agents of a junction: per incoming lane, the vehicle nearest the stop line, if
    it is within ``zone_length_m`` of it. Queued vehicles behind a lead are not active.
    """

    def __init__(
        self, junctions: dict[str, JunctionModel] | list[JunctionModel], zone_length_m: float
    ):
        models = junctions.values() if isinstance(junctions, dict) else junctions
        self.zone_length_m = zone_length_m
        #: lane id -> (junction id, lane length [m])
        self.lanes: dict[str, tuple[str, float]] = {
            lane: (j.id, length)
            for j in models
            for lane, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True)
        }

    def leads(self, snapshot: Snapshot) -> dict[str, list[int]]:
        """Junction id -> indices into ``snapshot`` of its active agents (sorted)."""
        best: dict[str, int] = {}
        pos = snapshot.lane_pos_m
        for i, lane in enumerate(snapshot.lane):
            if lane in self.lanes and (lane not in best or pos[i] > pos[best[lane]]):
                best[lane] = i
        out: dict[str, list[int]] = {}
        for lane, i in best.items():
            jid, length = self.lanes[lane]
            if length - pos[i] <= self.zone_length_m:
                out.setdefault(jid, []).append(i)
        for idx in out.values():
            idx.sort()
        return out
