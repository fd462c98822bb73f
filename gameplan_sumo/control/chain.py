"""Joint releases through approaches too short to stop on.

A movement of one controlled junction may lead onto an incoming lane of another that is too
short to stop on (``MIN_APPROACH_M``; in OSM networks, junction clusters split by a few
metres of road). A vehicle let go there cannot be held at the next stop line: its hold would
be refused and it would arrive unseen. So it is let go only when its way through the next
junction is clear too, and is *committed* there until it arrives (then it counts as released
there, with no hold): the next junction releases nothing that conflicts with it meanwhile.
"""

from __future__ import annotations

from collections.abc import Iterator

from ..model.agents import JunctionTraffic
from ..model.network import MIN_APPROACH_M, JunctionModel, Lane
from ..model.snapshot import Snapshot
from .network import ControlledNetwork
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
            edge = Lane.of(link.to_lane).edge
            b = junctions[bid]
            cands = tuple(c.index for c in b.links if Lane.of(c.from_lane).edge == edge)
            if cands:
                out[(jid, link.index)] = (bid, link.to_lane, cands)
    return out


class ShortApproaches:
    """Which movements lead onto another junction's short approach, and the commitments
    made there (``JunctionState.committed``: vehicle -> (links it may take, junction it comes
    from, lane it comes onto)); released vehicles are admitted by the controller."""

    def __init__(self, network: ControlledNetwork, state: dict[str, JunctionState]) -> None:
        self.next = short_approaches(network.models)
        self._network = network
        self._state = state

    def path_clear(self, jid: str, link: int | None, seen: tuple[str, ...] = ()) -> bool:
        """Could a vehicle let go on ``link`` at ``jid`` cross the junctions it reaches from
        there by approaches too short to stop on (none of their taken movements conflicts
        with any it may take there)?"""
        nxt = self.next.get((jid, link)) if link is not None else None
        if nxt is None or nxt[0] in seen:
            return True
        bid, lane, links = nxt
        busy = self._state[bid].busy(lane)
        model = self._network.models[bid]
        return not any(model.conflicts_with_any(c, busy) for c in links) and all(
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
        return nxt is not None and self._let_go_at(nxt[0], v)

    def let_go_ahead(self, v: str, lane: str) -> bool:
        """Has the junction whose approach ``lane`` is (an incoming lane or a feeder) let
        ``v`` go already (released or committed: let go while still leaving the junction
        before; its speed mode is that junction's now)?"""
        ahead = self._network.junction_of.get(lane)
        return ahead is not None and self._let_go_at(ahead, v)

    def _let_go_at(self, jid: str, v: str) -> bool:
        state = self._state[jid]
        return v in state.released or v in state.committed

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
        in_network: dict[str, int],
    ) -> Iterator[tuple[str, int | None]]:
        """Committed vehicles that have entered ``j``'s box, with the movement they took (to
        be released there: they could not stop); ones that went elsewhere are forgotten. One
        still on an approach stays committed, blocking every movement it may take from its
        edge, and is neither held nor an agent: it may still change lanes (fkk_in: a car let
        go through gneJ30 onto a 3 m approach changed lanes there and took another movement
        through gneJ21 than its lane had said, into a bicycle let go meanwhile)."""
        if not j.committed:
            return
        network, jid = self._network, j.model.id
        on = {snap.ids[i] for idx in traffic.on_lanes.values() for i in idx}
        inside = {snap.ids[i]: i for i in traffic.inside}
        for v, (_, src, _) in list(j.committed.items()):
            if v in inside:
                del j.committed[v]
                if v in j.released:
                    continue
                link = network.entered_by(snap.lane[inside[v]])
                yield v, link.index if link else None
            elif v in on:
                continue  # on its way in: committed still
            elif v not in present and (v not in in_network or not self.coming(jid, v, src)):
                del j.committed[v]
