"""The controlled junctions as the controller looks them up: one index, built once (pure).

Every part of the controller (holds, releases, joint releases through short approaches,
flowing traffic, the box and gridlock guards) asks this index which junction a lane leads
to, how far its stop line is, which movement a vehicle takes and which movement an internal
lane belongs to, instead of keeping maps of its own.
"""

from __future__ import annotations

import dataclasses

from ..model.agents import ActiveAgentIndex
from ..model.network import JunctionModel, Link
from ..model.snapshot import Snapshot


def with_priority(junctions: dict[str, JunctionModel], priority: str) -> dict[str, JunctionModel]:
    """The junctions as controlled under ``control.priority``: with ``flow`` the major lanes
    of priority junctions flow; with ``auction`` they are held like every other approach."""
    if priority not in ("flow", "auction"):
        raise ValueError(f"control.priority: must be flow or auction, got {priority!r}")
    if priority == "auction":
        return {
            jid: dataclasses.replace(j, major_lanes=frozenset()) if j.major_lanes else j
            for jid, j in junctions.items()
        }
    return {
        jid: dataclasses.replace(j, flowing_lanes=j.flowing_lanes | j.major_lanes)
        if j.major_lanes
        else j
        for jid, j in junctions.items()
    }


class ControlledNetwork:
    """The junctions under control, their approach lanes and movements."""

    def __init__(self, junctions: dict[str, JunctionModel], index: ActiveAgentIndex) -> None:
        #: junction id -> its model
        self.models = junctions
        #: The run's active-agent index (one pass over each snapshot for everyone).
        self.index = index
        #: approach lane (incoming lane or feeder of a short one) -> (junction, distance
        #: from the lane's start to that junction's stop line [m])
        self.approaches = index.lanes
        #: approach lane -> its junction
        self.junction_of = {lane: jid for lane, (jid, _) in self.approaches.items()}
        #: approach lane -> distance from its start to its junction's stop line [m]
        self.stop_line_m = {lane: end for lane, (_, end) in self.approaches.items()}
        #: Own length of every lane a hold may be placed on (incoming lanes, feeders) [m].
        self.own_length_m = {
            lane: length
            for j in junctions.values()
            for lane, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True)
        }
        self.own_length_m.update(
            {f.lane: f.length_m for j in junctions.values() for f in j.feeders}
        )
        #: first internal lane of a movement -> (its junction, the movement)
        self.via = {link.via_lane: (jid, link) for jid, j in junctions.items() for link in j.links}
        #: Every incoming lane of a controlled junction (where drivers meet the controller).
        self.controlled_lanes = frozenset(self.approaches)

    @property
    def zone_length_m(self) -> float:
        return self.index.zone_length_m

    def movement(
        self, jid: str, lane: str, next_edge: str, after_next_edge: str = ""
    ) -> Link | None:
        """The movement at ``jid`` of a vehicle on ``lane`` whose route goes on to
        ``next_edge`` and ``after_next_edge`` (see :meth:`JunctionModel.movement`)."""
        return self.models[jid].movement(lane, next_edge, after_next_edge)

    def movement_of(self, jid: str, snap: Snapshot, i: int) -> Link | None:
        """The movement at ``jid`` of vehicle ``i`` of ``snap`` (None: unknown)."""
        return self.models[jid].movement(snap.lane[i], *snap.next_edges(i))

    def entered_by(self, via_lane: str) -> Link | None:
        """The movement whose first internal lane is ``via_lane`` (None: not a controlled one)."""
        hit = self.via.get(via_lane)
        return hit[1] if hit else None
