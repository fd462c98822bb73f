"""The junction controller: auctions turn into a turn order that SUMO vehicles follow.

One pass per step over all controlled junctions (sees only snapshots, returns commands):

1. every vehicle on a stoppable incoming lane gets a hold at the stop line as soon as it
   is seen (on the lane that leads to its next edge), early enough to brake comfortably;
2. the active agents of a junction are the lead vehicles of its incoming lanes inside the
   control zone; whenever that set changes, a new auction orders them (vehicles already
   released keep their place);
3. agents are released in auction order: an agent goes when its movement conflicts with
   no released vehicle still on the junction and with no agent ahead of it that has not
   gone yet (``concurrent: true``), or only when the junction is empty and it is first
   (``concurrent: false``, the paper's one at a time);
4. traffic on flowing lanes (a roundabout's ring, a highway's main road) is never stopped:
   when a conflicting vehicle has been released before it, it is slowed to open a gap;
5. a watchdog releases the first agent when nothing has moved for ``watchdog_s`` (the
   documented deadlock resolution; each one is recorded);
6. don't block the box: no release into an exit lane queued back to the junction; when
   junctions wait for each other's queues in a cycle, the cycle is dissolved (no entries
   into its lanes, exits from it first: ``gameplan_sumo/control/gridlock.py``).

A released vehicle gets speed mode 23: it ignores approaching foes (held ones, or flowing
traffic that is at least ``merge_gap_s`` away and slowing down for it) but not vehicles already
on the junction.
"""

from __future__ import annotations

import numpy as np

from ..model.agents import ActiveAgentIndex, JunctionTraffic
from ..model.commands import (
    Command,
    CommandRefused,
    HoldAtStopLine,
    Release,
    SetSpeed,
    SetSpeedMode,
    SpeedMode,
)
from ..model.network import JunctionModel
from ..model.snapshot import Snapshot
from .auction import run_auction
from .bidding import Bidder
from .box import BoxGuard
from .chain import ShortApproaches
from .events import AuctionHeld, ControllerEvents, EntryKind, JunctionEntry, VehicleReleased
from .flowing import FlowingTraffic
from .gridlock import GridlockPrevention
from .settings import ControlConfig
from .state import JunctionState as _Junction


class TurnController:
    """Runs the auctions of every controlled junction and enforces the turn orders."""

    def __init__(
        self,
        junctions: dict[str, JunctionModel],
        bidder: Bidder,
        strategy: str,
        settings: ControlConfig,
        concurrent: bool,
        rng: np.random.Generator,
        index: ActiveAgentIndex | None = None,
    ) -> None:
        self.bidder = bidder
        self.strategy = strategy
        self.settings = settings
        self.concurrent = concurrent
        self.rng = rng
        self.junctions = {jid: _Junction(j) for jid, j in junctions.items()}
        #: Where the agents are (the run's shared index, or one of its own).
        self.agents_index = index or ActiveAgentIndex(junctions.values(), settings.zone_length_m)
        self._lane = self.agents_index.lanes
        self.flowing = FlowingTraffic(
            settings, {lane: end for lane, (_, end) in self._lane.items()}
        )
        #: Own length of every lane a hold may be placed on (incoming lanes, feeders) [m].
        self._own_length = {
            lane: length
            for j in junctions.values()
            for lane, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True)
        }
        self._own_length.update({f.lane: f.length_m for j in junctions.values() for f in j.feeders})
        self._via = {
            link.via_lane: (jid, link.index) for jid, j in junctions.items() for link in j.links
        }
        #: Joint releases: a vehicle let go onto an approach of another controlled junction
        #: too short to stop on goes through there too.
        self.chain = ShortApproaches(junctions, self.junctions)
        #: Every incoming lane of a controlled junction (where drivers meet the controller).
        self.controlled_lanes = frozenset(self._lane)
        #: Don't block the box: which exit lanes have no room right now.
        self.box = BoxGuard(
            junctions.values(),
            settings.exit_room_m,
            settings.exit_slow_m_s,
            settings.gridlock_room_m if settings.gridlock_clear_s > 0 else 0.0,
        )
        #: vehicle -> (junction, movement) of its latest hold, to place a refused one.
        self._hold_of: dict[str, tuple[str, int | None]] = {}
        #: Vehicles whose hold SUMO refused: driven through as uncontrolled arrivals.
        self.unheld_arrivals = 0
        self._next_auction = 0
        #: What the controller did (the evaluation side adds valuations, welfare, outcomes).
        self.events = ControllerEvents()
        #: Short cycles kept from filling up; waits-for cycles found and dissolved.
        self.gridlock = GridlockPrevention(
            junctions.values(), self._lane, settings, self.events.gridlocks
        )
        self.defected: set[str] = set()

    # -- what drivers are told (the TurnOrderControl interface) ---------------------------

    @property
    def junction_ids(self) -> tuple[str, ...]:
        return tuple(self.junctions)

    def movement(self, junction: str, lane: str, next_edge: str) -> int | None:
        link = self.junctions[junction].model.link_for(lane, next_edge)
        return link.index if link else None

    def turn_order(self, jid: str) -> tuple[str, ...]:
        """The current turn order at ``jid`` (vehicles still waiting, first to go first)."""
        j = self.junctions[jid]
        return tuple(v for v in j.result.order if v not in j.released) if j.result else ()

    def held_agents(self, jid: str) -> list[str]:
        """Active agents at ``jid`` that are being held, sorted (set order varies between
        processes; anything drawing random numbers per agent must see a fixed order)."""
        j = self.junctions[jid]
        return sorted(v for v in j.agents if v in j.held)

    def auction_of(self, jid: str) -> int:
        return self.junctions[jid].auction_id

    def note_defection(self, vehicle: str, jid: str, link: int | None, now_s: float) -> None:
        """A driver broke form: it is no longer held, and blocks conflicting movements
        until it has left the junction."""
        j = self.junctions[jid]
        j.held.discard(vehicle)
        j.released[vehicle] = link
        self.chain.commit(jid, vehicle, (link,))
        self.defected.add(vehicle)
        self._log_crossing(j, vehicle, now_s, "defected")

    def _log_crossing(self, j: _Junction, v: str, now: float, how: EntryKind) -> None:
        self.events.entries.append(
            JunctionEntry(j.model.id, v, how, now, j.active_since.get(v, now))
        )

    # -- the step --------------------------------------------------------------------------

    def decide(self, snap: Snapshot) -> list[Command]:
        self.bidder.observe(snap)
        traffic = self.agents_index.traffic(snap)
        self.box.observe(snap)
        self.gridlock.observe(snap)
        in_network = set(snap.ids)
        commands: list[Command] = []
        for jid, j in self.junctions.items():
            t = traffic[jid]
            busy = t.on_lanes or t.inside or t.in_transit
            if not (busy or j.held or j.released or j.slowed or j.agents or j.committed):
                j.zone_entry_s.clear()  # nobody here: nothing to decide, nothing to remember
                j.active_since.clear()
                j.last_progress_s = snap.time_s  # the watchdog counts from the next arrival
                continue
            commands += self._junction_step(j, snap, t, in_network)
        return commands

    def _junction_step(
        self, j: _Junction, snap: Snapshot, traffic: JunctionTraffic, in_network: set[str]
    ) -> list[Command]:
        model, now = j.model, snap.time_s
        on_lanes, inside = traffic.on_lanes, traffic.inside
        cmds: list[Command] = []
        present: set[str] = set()
        if j.released or j.held or j.committed:
            present = {snap.ids[i] for idx in on_lanes.values() for i in idx} | {
                snap.ids[i] for i in (*inside, *traffic.in_transit)
            }
        # 0. vehicles let go upstream into a too-short approach: released here on arrival
        for v in self.chain.arrivals(j, snap, traffic, present, in_network):
            self._log_crossing(j, v, now, "unheld")
        # 1. vehicles that left the junction
        for v in [v for v in j.released if v not in present]:
            link = j.released.pop(v)
            j.zone_entry_s.pop(v, None)
            j.active_since.pop(v, None)
            j.last_progress_s = now
            if v in in_network and not self.chain.goes_on(j.model.id, v, link):
                cmds.append(SetSpeedMode(v, SpeedMode.default()))
            self.defected.discard(v)
        for v in [v for v in j.held if v not in present]:
            j.held.discard(v)  # left without a release: teleported or removed
            j.zone_entry_s.pop(v, None)
            j.active_since.pop(v, None)
        # 2. vehicles on the junction that nobody released (flowing traffic, failed holds)
        for i in inside:
            v = snap.ids[i]
            if v not in j.released:
                j.held.discard(v)
                j.released[v] = self._via.get(snap.lane[i], (None, None))[1]
                j.last_progress_s = now
                self._log_crossing(j, v, now, "unheld")
                self.chain.commit(j.model.id, v, (j.released[v],))
        # 3. holds, zone entries, active agents
        zone, ids, pos, nxt = (
            self.agents_index.zone_length_m,
            snap.ids,
            snap.lane_pos_m,
            snap.next_edge,
        )
        released, held, zone_entry = j.released, j.held, j.zone_entry_s
        leads: dict[str, int] = {}
        for lane, idx in on_lanes.items():
            flowing = lane in model.flowing_lanes
            stop_line = self._lane[lane][1]
            for i in idx:
                v = ids[i]
                if v in released:
                    continue
                if stop_line - pos[i] <= zone:
                    zone_entry.setdefault(v, now)
                if not flowing and v not in held:
                    cmds.append(self._hold(model, v, lane, nxt[i] if nxt else ""))
                    held.add(v)
            lead = traffic.leads[lane]
            v = ids[lead]
            if v not in released and stop_line - pos[lead] <= zone:
                leads[v] = lead
                j.active_since.setdefault(v, now)
        # 4. a new auction when the set of active agents changes
        agents = frozenset(leads)
        if agents != j.agents:
            j.agents = agents
            if agents:
                self._auction(j, snap, leads, on_lanes, now)
        # 5. releases in turn order, slowing flowing traffic that must yield
        cmds += self._release(j, snap, leads, on_lanes, now)
        return cmds

    def _hold(self, model: JunctionModel, v: str, lane: str, next_edge: str) -> HoldAtStopLine:
        """Stop at the end of the lane that leads to the vehicle's next edge (on a feeder of a
        too-short approach: at the feeder's end)."""
        link = model.link_for(lane, next_edge)
        self._hold_of[v] = (model.id, link.index if link else None)
        stop_lane = link.from_lane if link and link.from_lane in self._own_length else lane
        edge, index = stop_lane.rsplit("_", 1)
        pos = self._own_length[stop_lane] - self.settings.stop_before_end_m
        return HoldAtStopLine(v, edge, int(index), max(0.0, pos))

    def note_refused(self, refused: list[CommandRefused], now_s: float) -> None:
        """SUMO refused these commands. A vehicle whose hold was refused (too close to brake,
        an approach too short) cannot be stopped: it is an uncontrolled arrival, and blocks
        conflicting movements until it has left the junction."""
        for r in refused:
            if not isinstance(r.command, HoldAtStopLine):
                continue
            v = r.command.vehicle
            jid, link = self._hold_of.get(v, (None, None))
            j = self.junctions.get(jid) if jid is not None else None
            if j is None or v not in j.held:
                continue
            j.held.discard(v)
            j.released[v] = link
            self.unheld_arrivals += 1
            self._log_crossing(j, v, now_s, "unheld")
            self.chain.commit(j.model.id, v, (link,))

    def _auction(
        self,
        j: _Junction,
        snap: Snapshot,
        leads: dict[str, int],
        on_lanes: dict[str, list[int]],
        now: float,
    ) -> None:
        agents = sorted(leads)
        queued = {}
        for idx in on_lanes.values():
            lane_vehicles = sorted(idx, key=lambda i: -snap.lane_pos_m[i])
            if snap.ids[lane_vehicles[0]] in leads:
                queued[snap.ids[lane_vehicles[0]]] = [snap.ids[i] for i in lane_vehicles[1:]]
        bids = self.bidder.bids(j.model.id, agents, queued, j.zone_entry_s, now)
        j.result = run_auction(bids, self.rng)
        j.auction_id = self._next_auction
        self._next_auction += 1
        self.events.auctions.append(
            AuctionHeld(
                auction_id=j.auction_id,
                junction=j.model.id,
                time_s=now,
                strategy=self.strategy,
                concurrent=self.concurrent,
                order=j.result.order,
                bids=tuple(j.result.bids.tolist()),
                slot_quality=tuple(j.result.slot_quality.tolist()),
                payments=tuple(j.result.payments.tolist()),
                released_before=tuple(sorted(j.released)),
            )
        )

    def _movement(self, j: _Junction, snap: Snapshot, i: int) -> int | None:
        link = j.model.link_for(snap.lane[i], snap.next_edge[i] if snap.next_edge else "")
        return link.index if link else None

    def _conflicts(self, j: _Junction, link: int | None, others: list[int | None]) -> bool:
        if link is None:
            return bool(others)  # unknown movement: assume the worst
        return any(o is None or j.model.conflict(link, o) for o in others)

    def _release(
        self,
        j: _Junction,
        snap: Snapshot,
        leads: dict[str, int],
        on_lanes: dict[str, list[int]],
        now: float,
    ) -> list[Command]:
        s, cmds = self.settings, []
        if j.result is None:
            return cmds
        pending = [v for v in j.result.order if v in leads and v not in j.released]
        if not pending and not j.slowed:
            return cmds
        links = {v: self._movement(j, snap, leads[v]) for v in pending}
        by_index = j.model.links_by_index()
        exits = {v: by_index[k].to_lane for v, k in links.items() if k is not None}
        gridlock = self.gridlock
        if gridlock.dissolving:  # its exits go first
            pending.sort(key=lambda v: not gridlock.leaves(snap.lane[leads[v]], exits.get(v, "")))
        ahead: list[int | None] = []  # movements of agents ahead in the order still waiting
        held_ahead: list[int | None] = []  # ...of those, the held (not flowing) ones
        for v in pending:
            i = leads[v]
            link = links[v]
            busy = self.chain.busy(j, snap.lane[i])
            if exits.get(v) in self.box.filling:
                gridlock.note_queued(snap.lane[i], exits[v])  # a gridlock forming?
            if snap.lane[i] in j.model.flowing_lanes:
                # flowing traffic behind a vehicle that has (or is about to have) the turn
                # slows down to open the gap; it is never held
                must_yield = self._conflicts(j, link, busy) or self._conflicts(j, link, held_ahead)
                cmds += self.flowing.yield_to(j.slowed, v, snap.speed_m_s[i], must_yield)
                ahead.append(link)
                continue
            if self.concurrent:
                free = not self._conflicts(j, link, busy) and not self._conflicts(j, link, ahead)
            else:
                free = not busy and not ahead
            if free and not self.flowing.gap_is_open(j.model, snap, link, on_lanes):
                free = False
            if free and not self.chain.path_clear(j.model.id, link):
                free = False  # it could not stop behind this junction: wait for the next one
            if not self.box.has_room(j.model, link):
                continue  # don't block the box: it keeps its turn, others may go meanwhile
            if not gridlock.may_enter(snap.lane[i], exits.get(v, "")):
                continue  # not into a gridlock's (or a full cycle's) lane: it keeps its turn
            if free:
                cmds += self._go(j, v, link, now, forced=False)
            else:
                ahead.append(link)
                held_ahead.append(link)
        if now - j.last_progress_s >= s.watchdog_s:
            waiting = [
                v
                for v in pending
                if v in j.held
                and self.box.has_room(j.model, links[v])
                and gridlock.may_enter(snap.lane[leads[v]], exits.get(v, ""))
            ]
            if waiting:
                v = waiting[0]
                cmds += self._go(j, v, links[v], now, forced=True)
        for v in [v for v in j.slowed if v not in leads]:  # slowed vehicles that went on
            j.slowed.discard(v)
            cmds.append(SetSpeed(v, -1.0))
        return cmds

    def _go(
        self, j: _Junction, v: str, link: int | None, now: float, forced: bool
    ) -> list[Command]:
        if link is not None:
            move = j.model.links_by_index()[link]
            self.gridlock.note_entry(v, move.from_lane, move.to_lane)
        j.held.discard(v)
        j.released[v] = link
        j.last_progress_s = now
        self._log_crossing(j, v, now, "forced" if forced else "released")
        self.chain.commit(j.model.id, v, (link,))
        self.bidder.on_release(v, j.result)
        self.events.releases.append(VehicleReleased(j.auction_id, j.model.id, v, now, forced))
        # forced by the watchdog: with SUMO's own checks, as nobody arranged a free path for it
        mode = SpeedMode.default() if forced else SpeedMode.released()
        return [Release(v), SetSpeedMode(v, mode)]
