"""The junction controller: auctions turn into a turn order that SUMO vehicles follow.

One pass per step over all controlled junctions (sees only snapshots, returns commands):

1. every vehicle on a stoppable incoming lane gets a hold at the stop line as soon as it
   is seen (on the lane that leads to its next edge), early enough to brake comfortably;
2. the active agents of a junction are the lead vehicles of its incoming lanes inside the
   control zone; whenever that set changes, a new auction orders them (vehicles already
   released keep their place);
3. agents are released in auction order when no release rule objects (``control/rules.py``):
   e.g. its movement conflicts with no released vehicle still on the junction and with no
   agent ahead of it that has not gone yet (``concurrent: true``), or only when the junction
   is empty and it is first (``concurrent: false``, the paper's one at a time);
4. traffic on flowing lanes (a roundabout's ring, a main road) is never held: when a
   conflicting vehicle has been released before it, it is slowed to open a gap (and stops
   before the line for one that may stand or crawl in its way); an agent waiting for
   flowing traffic holds up nobody behind it;
5. a watchdog releases the first agent when nothing has moved for ``watchdog_s`` while a
   held agent waited;
6. don't block the box: no release into an exit lane queued back to the junction; waits-for
   cycles of junctions are dissolved (``control/gridlock.py``);
7. with ``pacing: advisory``, held vehicles on their way are slowed to arrive at their turn
   (``control/pacing.py``).

A released vehicle gets speed mode 23: it ignores approaching foes (held ones, or flowing
traffic slowing down for it) but not vehicles already on the junction.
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
from ..model.network import JunctionModel, Lane
from ..model.snapshot import Snapshot
from .auctioneer import Auctioneer
from .bidding import Bidder
from .box import BoxGuard
from .chain import ShortApproaches
from .events import ControllerEvents, EntryKind, JunctionEntry, VehicleReleased
from .flowing import FlowingTraffic
from .gridlock import GridlockPrevention
from .network import ControlledNetwork, with_priority
from .pacing import Pacer
from .rules import Candidate, ReleasePass, default_rules, objection
from .settings import ControlConfig
from .state import JunctionState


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
        index = index or ActiveAgentIndex(junctions.values(), settings.zone_length_m)
        junctions = with_priority(junctions, settings.priority)
        #: The controlled junctions, their lanes and movements, looked up in one place.
        self.network = ControlledNetwork(junctions, index)
        self.junctions = {jid: JunctionState(j) for jid, j in junctions.items()}
        #: Every incoming lane of a controlled junction (where drivers meet the controller).
        self.controlled_lanes = self.network.controlled_lanes
        #: What the controller did (the evaluation side adds valuations, welfare, outcomes).
        self.events = ControllerEvents()
        #: Joint releases: a vehicle let go onto an approach of another controlled junction
        #: too short to stop on goes through there too.
        self.chain = ShortApproaches(self.network, self.junctions)
        self.flowing = FlowingTraffic(settings, self.network.stop_line_m)
        #: Don't block the box: which exit lanes have no room right now.
        self.box = BoxGuard(
            junctions.values(),
            settings.exit_room_m,
            settings.exit_slow_m_s,
            settings.gridlock_room_m if settings.gridlock_clear_s > 0 else 0.0,
        )
        #: Short cycles kept from filling up; waits-for cycles found and dissolved.
        self.gridlock = GridlockPrevention(
            junctions.values(), self.network.approaches, settings, self.events.gridlocks
        )
        #: Why a held agent may not go yet, asked in this order.
        self.rules = default_rules(self.box, self.gridlock, self.flowing, self.chain)
        #: held vehicle -> (junction, movement) of its hold, to place a refused one.
        self._hold_of: dict[str, tuple[str, int | None]] = {}
        self._where: dict[str, int] = {}
        #: Holds each junction's auctions and records them.
        self.auctioneer = Auctioneer(bidder, strategy, concurrent, rng, self.events)
        self.pacer = Pacer(settings, self.network) if settings.pacing == "advisory" else None

    # -- what drivers are told (the TurnOrderControl interface) ---------------------------

    @property
    def junction_ids(self) -> tuple[str, ...]:
        return tuple(self.junctions)

    def movement(self, junction: str, lane: str, next_edge: str) -> int | None:
        link = self.network.movement(junction, lane, next_edge)
        return link.index if link else None

    def turn_order(self, jid: str) -> tuple[str, ...]:
        """The current turn order at ``jid`` (vehicles still waiting, first to go first)."""
        return tuple(self.junctions[jid].waiting())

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
        self._admit(self.junctions[jid], vehicle, link, now_s, "defected", progress=False)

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
            if j is not None and v in j.held:
                self._admit(j, v, link, now_s, "unheld", progress=False)

    def _admit(
        self,
        j: JunctionState,
        v: str,
        link: int | None,
        now: float,
        how: EntryKind,
        progress: bool = True,
    ) -> None:
        """``v`` goes onto ``j`` on ``link``: released there, its entry logged, and committed
        to the junctions behind it that it cannot stop before; ``progress``: it counts as the
        junction's latest progress for the watchdog."""
        j.release(v, link, now if progress else None)
        self._hold_of.pop(v, None)
        self.events.entries.append(
            JunctionEntry(j.model.id, v, how, now, j.active_since.get(v, now))
        )
        self.chain.commit(j.model.id, v, (link,))

    # -- the step --------------------------------------------------------------------------

    def decide(self, snap: Snapshot) -> list[Command]:
        self.bidder.observe(snap)
        traffic = self.network.index.traffic(snap)
        self.box.observe(snap)
        self.gridlock.observe(snap)
        #: vehicle -> its index in this step's snapshot
        self._where = in_network = {v: i for i, v in enumerate(snap.ids)}
        commands: list[Command] = []
        for jid, j in self.junctions.items():
            t = traffic[jid]
            if not (t.on_lanes or t.inside or t.in_transit) and j.idle:
                j.rest(snap.time_s)
                continue
            commands += self._junction_step(j, snap, t, in_network)
        return commands

    def _junction_step(
        self, j: JunctionState, snap: Snapshot, traffic: JunctionTraffic, in_network: dict[str, int]
    ) -> list[Command]:
        now = snap.time_s
        cmds: list[Command] = []
        present: set[str] = set()
        if j.released or j.held or j.committed:
            present = {snap.ids[i] for idx in traffic.on_lanes.values() for i in idx} | {
                snap.ids[i] for i in (*traffic.inside, *traffic.in_transit, *traffic.leaving)
            }
        # 0. vehicles let go upstream into a too-short approach: released here on arrival
        for v, link in self.chain.arrivals(j, snap, traffic, present, in_network):
            self._admit(j, v, link, now, "unheld")
        cmds += self._forget_gone(j, snap, present, in_network, now)
        # 2. vehicles on the junction that nobody released (flowing traffic, failed holds)
        for i in traffic.inside:
            v = snap.ids[i]
            if v not in j.released:
                link = self.network.entered_by(snap.lane[i])
                self._admit(j, v, link.index if link else None, now, "unheld")
        leads = self._holds_and_agents(j, snap, traffic, cmds)
        # 4. a new auction when the set of active agents changes
        agents = frozenset(leads)
        if agents != j.agents:
            j.agents = agents
            if agents:
                self.auctioneer.hold(j, snap, leads, traffic.on_lanes)
        # 5. releases in turn order, slowing flowing traffic that must yield
        cmds += self._release(j, snap, leads, traffic.on_lanes, now)
        return cmds

    def _forget_gone(
        self, j: JunctionState, snap: Snapshot, present: set[str], where: dict[str, int], now: float
    ) -> list[Command]:
        """1. Released vehicles that left the junction get SUMO's own checks back (unless
        let go by the next junction already); held ones that vanished are forgotten."""
        cmds: list[Command] = []
        chain = self.chain
        for v in [v for v in j.released if v not in present]:
            link, i = j.left(v, now), where.get(v)
            if i is None or chain.goes_on(j.model.id, v, link):
                continue
            if not chain.let_go_ahead(v, snap.lane[i]):
                cmds.append(SetSpeedMode(v, SpeedMode.default()))
        for v in [v for v in j.held if v not in present]:
            j.forget(v)  # left without a release: teleported or removed
            self._hold_of.pop(v, None)
        return cmds

    def _holds_and_agents(
        self, j: JunctionState, snap: Snapshot, traffic: JunctionTraffic, cmds: list[Command]
    ) -> dict[str, int]:
        """3. Holds for every vehicle newly seen on a stoppable approach, zone entries; returns
        the active agents (vehicle -> snapshot index)."""
        model, now = j.model, snap.time_s
        zone, ids, pos = self.network.zone_length_m, snap.ids, snap.lane_pos_m
        released, held, zone_entry, committed = j.released, j.held, j.zone_entry_s, j.committed
        stop_line_m = self.network.stop_line_m
        leads: dict[str, int] = {}
        for lane, idx in traffic.on_lanes.items():
            flowing = lane in model.flowing_lanes
            mixed = flowing and lane in model.major_lanes  # movements flow or yield
            stop_line = stop_line_m[lane]
            for i in idx:
                v = ids[i]
                if v in released or v in committed:
                    continue  # let go here, or on its way through from the junction before
                if stop_line - pos[i] <= zone:
                    zone_entry.setdefault(v, now)
                if mixed:
                    flowing = model.flows(lane, model.movement(lane, *snap.next_edges(i)))
                if not flowing and v not in held:
                    cmds.append(self._hold(model, snap, i))
                    held.add(v)
            lead = traffic.leads[lane]
            v = ids[lead]
            if v not in released and v not in committed and stop_line - pos[lead] <= zone:
                leads[v] = lead
                j.active_since.setdefault(v, now)
        return leads

    def _hold(self, model: JunctionModel, snap: Snapshot, i: int) -> HoldAtStopLine:
        """Stop at the end of the lane its movement starts from (on a feeder of a too-short
        approach: at the feeder's end)."""
        v, lane = snap.ids[i], snap.lane[i]
        link = model.movement(lane, *snap.next_edges(i))
        self._hold_of[v] = (model.id, link.index if link else None)
        own = self.network.own_length_m
        on_feeder = model.fed_by(lane) is not None
        stop_lane = Lane.of(
            link.from_lane if link and not on_feeder and link.from_lane in own else lane
        )
        pos = own[stop_lane.id] - self.settings.stop_before_end_m
        return HoldAtStopLine(v, stop_lane.edge, stop_lane.index, max(0.0, pos))

    def _release(
        self,
        j: JunctionState,
        snap: Snapshot,
        leads: dict[str, int],
        on_lanes: dict[str, list[int]],
        now: float,
    ) -> list[Command]:
        cmds: list[Command] = []
        if j.result is None:
            return cmds
        pending = [v for v in j.waiting() if v in leads]
        if not pending and not j.slowed and not j.paced:
            return cmds
        model, jid, gridlock = j.model, j.model.id, self.gridlock
        candidates, move_of = {}, {}
        for v in pending:
            move = move_of[v] = self.network.movement_of(jid, snap, leads[v])
            candidates[v] = Candidate.of(v, leads[v], snap, model, move, self.network.stop_line_m)
        if gridlock.dissolving:  # its exits go first
            pending.sort(
                key=lambda v: not gridlock.leaves(candidates[v].lane, candidates[v].exit_lane)
            )
        where, queued = j.whereabouts(snap, on_lanes, self._where, self.network)
        walk = ReleasePass(
            j,
            snap,
            on_lanes,
            self.concurrent,
            where=where,
            queued=queued,
            margin_s=self.settings.clearance_margin_s,
        )
        for v in pending:
            c = candidates[v]
            if c.exit_lane in self.box.filling:
                gridlock.note_queued(c.lane, c.exit_lane)  # a gridlock forming?
            if model.flows(c.lane, move_of.get(v)):
                # flowing traffic behind a vehicle that has (or is about to have) the turn
                # slows down to open the gap; it is never held; a major road yields only to
                # vehicles let onto the junction
                taken = walk.occupancy(c.lane)
                must_yield = j.blocked(c.link, taken) or (
                    c.lane not in model.major_lanes
                    and model.conflicts_with_any(c.link, walk.held_ahead)
                )
                # it stops before the line where the one it yields to may stand or crawl in
                # its way (slowed alone, a major-road vehicle came into the box with one: SUMO's
                # own checks miss pairs whose bodies touch where their centre lines do not),
                # unless by the timing bounds it cannot meet it
                stop = (
                    must_yield
                    and c.link is not None
                    and j.may_stand_in_path(c.link, taken, self.flowing.yield_speed(c.speed_m_s))
                    and j.blocked(c.link, taken, c, walk.margin_s)
                )
                cmds += self.flowing.yield_to(
                    j.slowed, v, c.speed_m_s, must_yield, c.to_stop_line_m if stop else None
                )
                walk.ahead.append(c)
                continue
            rule = objection(self.rules, walk, c)
            if rule is None:
                cmds += self._go(j, v, c.link, now, forced=False)
            elif not rule.stands_aside:
                walk.held_ahead.append(c.link)
                if rule.holds_up_behind:
                    walk.ahead.append(c)
        if self.pacer is not None:
            held = [candidates[v] for v in pending if v in j.held]
            cmds += self.pacer.advise(j, snap, held, on_lanes, walk.occupancy(""), now)
        if now - j.stuck_since(pending, now) >= self.settings.watchdog_s:
            cmds += self._watchdog(j, walk, [candidates[v] for v in pending], now)
        for v in [v for v in j.slowed if v not in leads]:  # slowed vehicles that went on
            j.slowed.discard(v)
            cmds.append(SetSpeed(v, -1.0))
        return cmds

    def _watchdog(
        self, j: JunctionState, walk: ReleasePass, pending: list[Candidate], now: float
    ) -> list[Command]:
        """Nothing moved for ``watchdog_s``: the first held agent with room behind goes, but
        not into a vehicle inside the box across its path (one waiting at its internal stop
        there is not protected by SUMO's own checks where the junction's shape is odd)."""
        # it overrides the turn order only: never no room behind, a gridlock, a missing gap
        aside = tuple(r for r in self.rules if r.stands_aside or not r.holds_up_behind)
        for c in pending:
            if c.vehicle not in j.held or j.blocked(c.link, j.inside(walk.occupancy(c.lane))):
                continue
            if objection(aside, walk, c) is None:
                return self._go(j, c.vehicle, c.link, now, forced=True)
        return []

    def _go(
        self, j: JunctionState, v: str, link: int | None, now: float, forced: bool
    ) -> list[Command]:
        if link is not None:
            move = j.model.links_by_index()[link]
            self.gridlock.note_entry(v, move.from_lane, move.to_lane)
        self._admit(j, v, link, now, "forced" if forced else "released")
        self.bidder.on_release(v, j.result)
        self.events.releases.append(VehicleReleased(j.auction_id, j.model.id, v, now, forced))
        # forced by the watchdog: with SUMO's own checks, as nobody arranged a free path for it
        mode = SpeedMode.default() if forced else SpeedMode.released()
        return [*Pacer.restore(j, (v,)), Release(v), SetSpeedMode(v, mode)]
