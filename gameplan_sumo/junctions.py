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
class JunctionModel:
    """One junction: its incoming lanes (with lengths [m]) and outgoing edges."""

    id: str
    node_type: str
    incoming_lanes: tuple[str, ...]
    incoming_lane_length_m: tuple[float, ...]
    outgoing_edges: tuple[str, ...]

    @property
    def internal_prefix(self) -> str:
        """SUMO names the internal lanes of junction J ``:J_<n>_<lane>``."""
        return f":{self.id}_"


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
    junctions = {}
    for jid in wanted:
        node = nodes[jid]
        lanes = [lane for e in node.getIncoming() for lane in e.getLanes()]
        junctions[jid] = JunctionModel(
            id=jid,
            node_type=node.getType(),
            incoming_lanes=tuple(lane.getID() for lane in lanes),
            incoming_lane_length_m=tuple(float(lane.getLength()) for lane in lanes),
            outgoing_edges=tuple(e.getID() for e in node.getOutgoing()),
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
