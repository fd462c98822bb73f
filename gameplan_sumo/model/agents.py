"""The paper's active agents, defined once: per incoming lane of a junction, the vehicle
nearest the stop line, if it is within the control zone.

The controller, the deadlock detector and profile evaluation all find agents here, with the
one zone setting (``control.zone_length_m``), so they can never disagree about who is
waiting at a junction.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from .network import JunctionModel, Lane, internal_lane_junction
from .snapshot import DEFAULT_LENGTH_M, Snapshot


@dataclass
class JunctionTraffic:
    """The vehicles of one snapshot at one junction, as indices into the snapshot (read
    only: junctions without traffic share one empty instance)."""

    #: Incoming lane -> vehicles on it, in snapshot order.
    on_lanes: dict[str, list[int]] = field(default_factory=dict)
    #: Incoming lane -> its vehicle nearest the stop line (the first one on a tie).
    leads: dict[str, int] = field(default_factory=dict)
    #: Vehicles on the junction's internal lanes.
    inside: list[int] = field(default_factory=list)
    #: Vehicles crossing the node between a feeder and a short approach (on their way here).
    in_transit: list[int] = field(default_factory=list)
    #: Vehicles whose front is on an exit lane but whose rear is still in the box (at
    #: junctions whose paths through the box are known).
    leaving: list[int] = field(default_factory=list)


class ActiveAgentIndex:
    """Finds the traffic and the active agents of many junctions in one pass over a snapshot."""

    def __init__(self, junctions: Iterable[JunctionModel], zone_length_m: float) -> None:
        junctions = list(junctions)
        self.zone_length_m = zone_length_m
        self.junction_ids = [j.id for j in junctions]
        #: lane id -> (junction id, distance from the lane's start to the stop line [m]):
        #: every incoming lane, and every feeder of a too-short one.
        self.lanes: dict[str, tuple[str, float]] = {
            lane: (j.id, length)
            for j in junctions
            for lane, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True)
        }
        self._junctions = frozenset(self.junction_ids)
        self._last: tuple[Snapshot, dict[str, JunctionTraffic]] | None = None
        #: node between a feeder and a short approach -> the junction it leads to
        self._transit: dict[str, str] = {}
        #: feeder lane -> the edge of the short approach it feeds: only vehicles heading
        #: there approach the junction
        self._feeds_edge: dict[str, str] = {}
        #: exit lane of a movement -> the junctions it leaves (where a vehicle's rear may
        #: still be in the box), for junctions whose paths are known
        self._exits: dict[str, tuple[str, ...]] = {}
        for j in junctions:
            if j.path_length_m:
                for lane in sorted({link.to_lane for link in j.links}):
                    self._exits[lane] = (*self._exits.get(lane, ()), j.id)
        for j in junctions:
            for f in j.feeders:
                if f.lane in self.lanes:
                    continue
                self.lanes[f.lane] = (j.id, f.length_m + f.beyond_m)
                self._feeds_edge[f.lane] = Lane.of(f.feeds).edge
                if f.via_node:
                    self._transit.setdefault(f.via_node, j.id)

    def lane_length_m(self, lane: str) -> float:
        """Distance from the start of ``lane`` to its junction's stop line [m]."""
        return self.lanes[lane][1]

    def in_zone(self, lane: str, lane_pos_m: float) -> bool:
        """Is a vehicle at ``lane_pos_m`` on incoming ``lane`` inside the control zone?"""
        return self.lanes[lane][1] - lane_pos_m <= self.zone_length_m

    def traffic(self, snapshot: Snapshot) -> dict[str, JunctionTraffic]:
        """Junction id -> its vehicles on incoming and internal lanes (computed once per
        snapshot: everyone who shares this index in a step shares the pass)."""
        if self._last is not None and self._last[0] is snapshot:
            return self._last[1]
        out = self._traffic(snapshot)
        self._last = (snapshot, out)
        return out

    def _traffic(self, snapshot: Snapshot) -> dict[str, JunctionTraffic]:
        busy: dict[str, JunctionTraffic] = {}
        pos, lanes, junctions = snapshot.lane_pos_m, self.lanes, self._junctions
        feeds, nxt, exits = self._feeds_edge, snapshot.next_edge, self._exits
        lengths = snapshot.length_m if len(snapshot.length_m) else None
        for i, lane in enumerate(snapshot.lane):
            left = exits.get(lane) if exits else None
            if left is not None and pos[i] < (DEFAULT_LENGTH_M if lengths is None else lengths[i]):
                for jid in left:
                    t = busy.get(jid) or busy.setdefault(jid, JunctionTraffic())
                    t.leaving.append(i)
            hit = lanes.get(lane)
            if hit is not None and nxt and lane in feeds and nxt[i] != feeds[lane]:
                hit = None  # on a feeder, but not heading for the short approach it feeds
            if hit is not None:
                t = busy.get(hit[0])
                if t is None:
                    t = busy[hit[0]] = JunctionTraffic()
                on_lane = t.on_lanes.get(lane)
                if on_lane is None:
                    t.on_lanes[lane] = [i]
                    t.leads[lane] = i
                else:
                    on_lane.append(i)
                    if pos[i] > pos[t.leads[lane]]:
                        t.leads[lane] = i
                continue
            jid = internal_lane_junction(lane)
            if jid is None:
                continue
            transit = jid not in junctions
            if transit:
                jid = self._transit.get(jid)
                if jid is None:
                    continue
            t = busy.get(jid) or busy.setdefault(jid, JunctionTraffic())
            (t.in_transit if transit else t.inside).append(i)
        out = dict.fromkeys(self.junction_ids, _NO_TRAFFIC)
        out.update(busy)
        return out

    def leads(
        self, snapshot: Snapshot, traffic: dict[str, JunctionTraffic] | None = None
    ) -> dict[str, list[int]]:
        """Junction id -> indices into ``snapshot`` of its active agents (sorted); junctions
        without one are left out."""
        traffic = self.traffic(snapshot) if traffic is None else traffic
        out: dict[str, list[int]] = {}
        pos, lanes, zone = snapshot.lane_pos_m, self.lanes, self.zone_length_m
        for jid, t in traffic.items():
            if not t.leads:
                continue
            agents = [i for lane, i in t.leads.items() if lanes[lane][1] - pos[i] <= zone]
            if agents:
                agents.sort()
                out[jid] = agents
        return out


#: The traffic of every junction nobody is at (shared, never changed).
_NO_TRAFFIC = JunctionTraffic()
