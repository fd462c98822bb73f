"""Joint releases through approaches too short to stop on.

A movement of one controlled junction may lead onto an incoming lane of another that is too
short to stop on (``MIN_APPROACH_M``; in OSM networks, junction clusters split by a few
metres of road). A vehicle let go there cannot be held at the next stop line: its hold would
be refused and it would arrive unseen. So it is let go only when its way through the next
junction is clear too, and is *committed* there until it arrives (then it counts as released
there, with no hold): the next junction releases nothing that conflicts with it meanwhile.
"""

from __future__ import annotations

from ..model.agents import JunctionTraffic
from ..model.network import MIN_APPROACH_M, JunctionModel
from ..model.snapshot import Snapshot
from .state import JunctionState


def short_approaches(
    junctions: dict[str, JunctionModel],
) -> dict[tuple[str, int], tuple[str, str, tuple[int, ...]]]:
    """(junction, movement) -> (the controlled junction behind it, the lane reached, that
    junction's movements from the lane's edge), for movements onto a held (not flowing)
    incoming lane shorter than ``MIN_APPROACH_M``: vehicles cannot be stopped there reliably."""
    short: dict[str, str] = {}
    for jid, j in junctions.items():
        for lane, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True):
            if length < MIN_APPROACH_M and lane not in j.flowing_lanes:
                short[lane] = jid
    out: dict[tuple[str, int], tuple[str, str, tuple[int, ...]]] = {}
    for jid, j in junctions.items():
        for link in j.links:
            bid = short.get(link.to_lane)
            if bid is None or bid == jid:
                continue
            edge = link.to_lane.rsplit("_", 1)[0]
            b = junctions[bid]
            cands = tuple(c.index for c in b.links if c.from_lane.rsplit("_", 1)[0] == edge)
            if cands:
                out[(jid, link.index)] = (bid, link.to_lane, cands)
    return out


class ShortApproaches:
    """Reads and updates the controller's per-junction state (``released``: vehicle -> link;
    ``committed``: vehicle -> (links it may take, junction it comes from, lane it comes onto))."""

    def __init__(self, models: dict[str, JunctionModel], state: dict[str, JunctionState]) -> None:
        self.next = short_approaches(models)
        self._models = models
        self._state = state
        self._via = {link.via_lane: link for j in models.values() for link in j.links}

    def _conflicts(self, jid: str, link: int | None, others: list[int | None]) -> bool:
        if link is None:
            return bool(others)
        model = self._models[jid]
        return any(o is None or model.conflict(link, o) for o in others)

    def busy(self, j: JunctionState, lane: str = "") -> list[int | None]:
        """Movements taken at ``j``: released vehicles still on it, and every movement a
        vehicle committed to it may take (but not for vehicles on ``lane``, the lane it
        comes onto: it will queue behind them)."""
        busy = list(j.released.values())
        for links, _, onto in j.committed.values():
            if onto != lane:
                busy += links
        return busy

    def path_clear(self, jid: str, link: int | None, seen: tuple[str, ...] = ()) -> bool:
        """Could a vehicle let go on ``link`` at ``jid`` cross the junctions it reaches from
        there by approaches too short to stop on (none of their taken movements conflicts
        with any it may take there)?"""
        nxt = self.next.get((jid, link)) if link is not None else None
        if nxt is None or nxt[0] in seen:
            return True
        bid, lane, links = nxt
        busy = self.busy(self._state[bid], lane)
        return not any(self._conflicts(bid, c, busy) for c in links) and all(
            self.path_clear(bid, c, (*seen, jid)) for c in links
        )

    def commit(
        self, jid: str, v: str, links: tuple[int | None, ...], seen: tuple[str, ...] = ()
    ) -> None:
        """``v`` goes on ``links`` at ``jid``: it is committed to every junction it reaches
        from there by an approach too short to stop on (transitively)."""
        for link in links:
            nxt = self.next.get((jid, link)) if link is not None else None
            if nxt is None or nxt[0] in seen:
                continue
            bid, lane, cands = nxt
            b = self._state[bid]
            if v in b.released:
                continue
            b.committed[v] = (cands, jid, lane)
            self.commit(bid, v, cands, (*seen, jid))

    def goes_on(self, jid: str, v: str, link: int | None) -> bool:
        """Has ``v``, leaving ``jid`` on ``link``, been let go at the next junction too (it
        keeps its speed mode)?"""
        nxt = self.next.get((jid, link)) if link is not None else None
        if nxt is None:
            return False
        b = self._state[nxt[0]]
        return v in b.released or v in b.committed

    def coming(self, jid: str, v: str, src: str) -> bool:
        """Is ``v`` still on its way from junction ``src`` to ``jid``?"""
        s = self._state[src]
        if v in s.committed:
            return True
        if v not in s.released:
            return False
        link = s.released[v]
        return link is None or self.next.get((src, link), ("",))[0] == jid

    def arrivals(
        self,
        j: JunctionState,
        snap: Snapshot,
        traffic: JunctionTraffic,
        present: set[str],
        in_network: set[str],
    ) -> list[str]:
        """Committed vehicles that have arrived at ``j`` are released there on the movement
        they take (no hold: they could not stop), and returned; ones that went elsewhere are
        forgotten."""
        if not j.committed:
            return []
        model, arrived = j.model, []
        on = {snap.ids[i]: i for idx in traffic.on_lanes.values() for i in idx}
        inside = {snap.ids[i]: i for i in traffic.inside}
        for v, (_, src, _) in list(j.committed.items()):
            if v in on or v in inside:
                del j.committed[v]
                if v in j.released:
                    continue
                if v in on:
                    i = on[v]
                    link = model.link_for(snap.lane[i], snap.next_edge[i] if snap.next_edge else "")
                else:
                    link = self._via.get(snap.lane[inside[v]])
                j.held.discard(v)
                j.released[v] = link.index if link else None
                j.last_progress_s = snap.time_s
                arrived.append(v)
                self.commit(model.id, v, (j.released[v],))
            elif v not in present and (v not in in_network or not self.coming(model.id, v, src)):
                del j.committed[v]
        return arrived
