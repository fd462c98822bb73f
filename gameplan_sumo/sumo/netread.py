"""Reading a ``.net.xml`` with sumolib into the pure network model (junctions, movements,
conflicts, flowing lanes, source and sink edges, routes)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import sumolib

from ..model.errors import ScenarioError
from ..model.network import (
    MIN_APPROACH_M,
    UPSTREAM_LOOK_M,
    Feeder,
    JunctionModel,
    Link,
    NetworkModel,
    Upstream,
)
from .junction_geometry import with_clearances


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
    # a lane none of whose movements conflicts with any other is never held: it flows
    links_by = {link.index: link for link in links}
    in_conflict = {links_by[a].from_lane for a, _ in foes}
    free = {link.from_lane for link in links} - in_conflict
    major = {c.getFrom().getID() for c in node.getConnections() if c.getState() == "M"}
    minor = {e.getID() for e in node.getIncoming()} - major
    major -= ring_edges  # a ring already flows, yielding to the turn order
    return JunctionModel(
        id=node.getID(),
        node_type=node.getType(),
        incoming_lanes=tuple(lane.getID() for lane in lanes),
        incoming_lane_length_m=tuple(float(lane.getLength()) for lane in lanes),
        outgoing_edges=tuple(e.getID() for e in node.getOutgoing()),
        links=links,
        foes=foes,
        flowing_lanes=frozenset(
            lane.getID()
            for lane in lanes
            if _is_flowing(lane.getEdge(), node, ring_edges) or lane.getID() in free
        ),
        major_lanes=frozenset(
            lane.getID()
            for lane in lanes
            if node.getType() in PRIORITY_TYPES and minor and lane.getEdge().getID() in major
        ),
    )


#: Node types with a major road (links of state ``M``) and minor roads that yield to it.
PRIORITY_TYPES = frozenset({"priority", "priority_stop"})


def _upstream(node, lanes: set[str]) -> tuple[Upstream, ...]:
    """Every lane (and internal lane of a junction) within ``UPSTREAM_LOOK_M`` before the
    incoming ``lanes`` of ``node``, each by its shortest way there."""
    out: dict[str, Upstream] = {}
    incoming = {ln.getID() for e in node.getIncoming() for ln in e.getLanes()}
    frontier = [(ln, ln.getID(), 0.0) for e in node.getIncoming() for ln in e.getLanes()]
    frontier = [f for f in frontier if f[1] in lanes]
    while frontier:
        lane, toward, end_to_stop = frontier.pop()
        beyond = end_to_stop + float(lane.getLength())  # from the end of a lane before it
        if beyond > UPSTREAM_LOOK_M:
            continue
        next_edge = lane.getEdge().getID()
        for before in lane.getIncoming():
            bid = before.getID()
            if bid in incoming or not before.allows(VEHICLE_CLASS):
                continue
            if bid in out and out[bid].beyond_m <= beyond:
                continue
            out[bid] = Upstream(bid, toward, next_edge, float(before.getLength()), beyond)
            for c in before.getOutgoing():
                via = c.getViaLaneID()
                if via and c.getToLane().getID() == lane.getID():
                    out[via] = Upstream(via, toward, next_edge, 0.0, beyond)
            frontier.append((before, toward, beyond))
    return tuple(sorted(out.values(), key=lambda u: u.lane))


def _with_feeders(chosen: dict[str, JunctionModel], nodes: dict) -> dict[str, JunctionModel]:
    """Give every junction with a too-short incoming lane the lanes that lead onto it
    (unless they approach another controlled junction: the controller releases a vehicle
    into such a lane only together with the junction behind it; or end at a signal: the
    controller never holds traffic at a signal's stop line, and a short lane out of a signal
    flows), and its flowing and major lanes the lanes upstream of them, watched for gaps."""
    incoming = {lane for j in chosen.values() for lane in j.incoming_lanes}
    out = {}
    for jid, j in chosen.items():
        feeders, flowing, major = [], set(j.flowing_lanes), set(j.major_lanes)
        lanes = {ln.getID(): ln for e in nodes[jid].getIncoming() for ln in e.getLanes()}
        for lane_id, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True):
            if length >= MIN_APPROACH_M:
                continue
            lane = lanes[lane_id]
            via = lane.getEdge().getFromNode()
            if "traffic_light" in via.getType():
                # it cannot be held there, nor on the signal's lanes: its traffic comes as
                # the signal lets it, and is joined by gaps, like a ring's
                if lane_id not in major:
                    flowing.add(lane_id)
                continue
            for f in lane.getIncoming():
                if f.getID() in incoming or not f.allows(VEHICLE_CLASS):
                    continue
                feeders.append(
                    Feeder(f.getID(), lane_id, float(f.getLength()), length, via.getID())
                )
                if lane_id in j.flowing_lanes:
                    flowing.add(f.getID())
                if lane_id in j.major_lanes:
                    major.add(f.getID())
        upstream = _upstream(nodes[jid], flowing | major)
        out[jid] = dataclasses.replace(
            j,
            feeders=tuple(feeders),
            flowing_lanes=frozenset(flowing),
            major_lanes=frozenset(major),
            upstream=upstream,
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
    junctions = with_clearances(path, junctions)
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
