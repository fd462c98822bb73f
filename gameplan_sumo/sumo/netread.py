"""Reading a ``.net.xml`` with sumolib into the pure network model (junctions, movements,
conflicts, flowing lanes, source and sink edges, routes)."""

from __future__ import annotations

from pathlib import Path

import sumolib

from ..model.errors import ScenarioError
from ..model.network import JunctionModel, Link, NetworkModel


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
