"""Reading a ``.net.xml`` with sumolib into the pure network model (junctions, movements,
conflicts, flowing lanes, source and sink edges, routes)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import sumolib

from ..model.errors import ScenarioError
from ..model.network import MIN_APPROACH_M, Feeder, JunctionModel, Link, NetworkModel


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


#: SUMO node types whose right of way the controller can take over (no signal program).
CONTROLLABLE_TYPES = frozenset(
    {"priority", "priority_stop", "right_before_left", "left_before_right", "allway_stop", "zipper"}
)
#: The vehicle class demand is made for (routes respect its lane permissions).
VEHICLE_CLASS = "passenger"
_TURN = ("t", "T")


def _why_not_controlled(node, net_type: str) -> str | None:
    """Why a node with two or more incoming edges is left to SUMO (None: it can be controlled)."""
    if net_type.startswith("traffic_light"):
        return "signalized: keeps its signal program (set signals: remove to control it)"
    if net_type == "unregulated":
        return "unregulated: SUMO detects no junction collisions there"
    if net_type not in CONTROLLABLE_TYPES:
        return f"node type {net_type!r} is not controlled"
    return None


def _junction_model(node, ring_edges: set[str]) -> JunctionModel:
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
        if a.index != b.index and (node.areFoes(a.index, b.index) or node.areFoes(b.index, a.index))
    )
    return JunctionModel(
        id=node.getID(),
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


def _with_feeders(chosen: dict[str, JunctionModel], nodes: dict) -> dict[str, JunctionModel]:
    """Give every junction with a too-short incoming lane the lanes that lead onto it
    (unless they approach another controlled junction: the controller releases a vehicle
    into such a lane only together with the junction behind it)."""
    incoming = {lane for j in chosen.values() for lane in j.incoming_lanes}
    out = {}
    for jid, j in chosen.items():
        feeders, flowing = [], set(j.flowing_lanes)
        for lane_id, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True):
            if length >= MIN_APPROACH_M:
                continue
            edge_id = lane_id.rsplit("_", 1)[0]
            edge = next(e for e in nodes[jid].getIncoming() if e.getID() == edge_id)
            lane = next(ln for ln in edge.getLanes() if ln.getID() == lane_id)
            for f in lane.getIncoming():
                if f.getID() in incoming or not f.allows(VEHICLE_CLASS):
                    continue
                via = edge.getFromNode().getID()
                feeders.append(Feeder(f.getID(), lane_id, float(f.getLength()), length, via))
                if lane_id in j.flowing_lanes:
                    flowing.add(f.getID())
        out[jid] = (
            dataclasses.replace(j, feeders=tuple(feeders), flowing_lanes=frozenset(flowing))
            if feeders
            else j
        )
    return out


def _select(net, path: Path, junction_ids: list[str] | str) -> tuple[dict, dict[str, str]]:
    """The junctions to control and, for ``auto``, the ones left to SUMO with the reason.

    ``auto``: every unsignalized node of a controllable type whose movements conflict
    (possibly none). An explicit list must name nodes the controller can model."""
    nodes = {n.getID(): n for n in net.getNodes()}
    ring_edges = {str(e) for r in net.getRoundabouts() for e in r.getEdges()}
    if junction_ids != "auto":
        missing = [j for j in junction_ids if j not in nodes]
        if missing:
            raise ScenarioError(
                f"junctions: network {path.name} has no junction {missing[0]!r}"
                f" (it has {len(nodes)} nodes, e.g. {', '.join(sorted(nodes)[:6])})"
            )
        for jid in junction_ids:
            why = _why_not_controlled(nodes[jid], nodes[jid].getType())
            if why is not None:
                raise ScenarioError(f"junctions: {jid!r} cannot be controlled: {why}")
        chosen = {j: _junction_model(nodes[j], ring_edges) for j in junction_ids}
        return _with_feeders(chosen, nodes), {}
    chosen, skipped = {}, {}
    for jid in sorted(nodes):
        node = nodes[jid]
        if len(node.getIncoming()) < 2:
            continue
        why = _why_not_controlled(node, node.getType())
        model = _junction_model(node, ring_edges) if why is None else None
        if model is not None and not model.foes:
            why = "no conflicting movements"
        if why is None:
            chosen[jid] = model
        else:
            skipped[jid] = why
    # none at all (e.g. every junction keeps its signals) is a run of SUMO's own rules:
    # the caller says so (PreparedRun.notes), it is not an error
    return _with_feeders(chosen, nodes), skipped


def load_network_model(path: Path, junction_ids: list[str] | str = "auto") -> NetworkModel:
    """Junction, road graph and source/sink model of the network at ``path``, for passenger
    cars (lane permissions respected). See :func:`_select` for which junctions.

    Sources are the fringe edges nothing but a turnaround leads into, sinks the ones that
    lead nowhere but back; a network without a fringe (a plain grid) uses every edge for
    both, as SUMO's randomTrips does."""
    net = read_sumo_net(path)
    junctions, skipped = _select(net, path, junction_ids)
    edges = [e for e in net.getEdges() if e.getFunction() == "" and e.allows(VEHICLE_CLASS)]
    ids = {e.getID() for e in edges}
    successors: dict[str, set[str]] = {e.getID(): set() for e in edges}
    into: dict[str, set[str]] = {e.getID(): set() for e in edges}  # non-turnaround entries
    onward: dict[str, set[str]] = {e.getID(): set() for e in edges}  # non-turnaround exits
    for e in edges:
        for lane in e.getLanes():
            if not lane.allows(VEHICLE_CLASS):
                continue
            for c in lane.getOutgoing():
                to = c.getToLane()
                to_edge = to.getEdge().getID()
                if to_edge not in ids or not to.allows(VEHICLE_CLASS):
                    continue
                successors[e.getID()].add(to_edge)
                if c.getDirection() not in _TURN:
                    onward[e.getID()].add(to_edge)
                    into[to_edge].add(e.getID())
    sources = tuple(e.getID() for e in edges if not into[e.getID()] and onward[e.getID()])
    sinks = tuple(e.getID() for e in edges if not onward[e.getID()] and into[e.getID()])
    if not sources or not sinks:  # a closed network (e.g. a plain grid): no fringe to enter by
        sources = sinks = tuple(e.getID() for e in edges if successors[e.getID()])
    return NetworkModel(
        path=path,
        junctions=junctions,
        source_edges=sources,
        sink_edges=sinks,
        successors={k: tuple(sorted(v)) for k, v in successors.items()},
        edge_length_m={e.getID(): float(e.getLength()) for e in edges},
        normal_edges=tuple(e.getID() for e in edges),
        lane_speed_m_s={ln.getID(): float(ln.getSpeed()) for e in edges for ln in e.getLanes()},
        skipped_junctions=skipped,
    )
