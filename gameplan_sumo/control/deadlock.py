"""Deadlock detection at junctions, from observed snapshots only (pure, no SUMO).

A junction is deadlocked when at least two of its active agents (lead vehicles inside the
control zone) have stood still for ``standstill_s`` while no vehicle moved on the junction
itself (its internal lanes). This follows ``docs/experiment-design.md``: 10 s in episodes,
30 s in flows. Each deadlock is one :class:`DeadlockEvent`, from the moment the junction
fell quiet until something crosses again (``end_s`` is None if it never did).

When it is detected, the event records what its agents wait for: the junctions whose queues
fill the exit lanes they need (a slow vehicle within ``exit_room_m`` of the lane's start, the
controller's don't-block-the-box test), i.e. spillback; and whether the standing agents' lanes
then wait for each other in a cycle across deadlocked junctions (a gridlock, which no single
junction can resolve; the cycles of ``gameplan_sumo/control/gridlock.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..model.agents import ActiveAgentIndex
from ..model.network import JunctionModel, internal_lane_junction
from ..model.snapshot import Snapshot
from .box import BoxGuard
from .gridlock import cycles


@dataclass
class DeadlockEvent:
    junction: str
    start_s: float
    detected_s: float
    vehicles: tuple[str, ...]
    end_s: float | None = None
    #: Junctions whose queues fill the exit lanes the standing agents need ('' for an exit
    #: lane beyond the observed junctions); empty when no agent waits for room.
    waits_for: tuple[str, ...] = ()
    #: Its agents' lanes are part of a waits-for cycle of lanes across deadlocked junctions
    #: (a gridlock).
    in_cycle: bool = False

    @property
    def resolved(self) -> bool:
        return self.end_s is not None


@dataclass
class _JunctionState:
    quiet_since: float | None = None
    open_event: DeadlockEvent | None = None


@dataclass
class DeadlockDetector:
    """Feed it every snapshot with :meth:`update`; read :attr:`events` at the end."""

    junctions: dict[str, JunctionModel]
    standstill_s: float = 30.0
    speed_threshold_m_s: float = 0.1
    zone_length_m: float = 50.0
    #: The run's shared active-agent index (built here from the settings above if not given).
    index: ActiveAgentIndex | None = None
    #: An exit lane has no room while a vehicle slower than ``exit_slow_m_s`` [m/s] is within
    #: ``exit_room_m`` [m] of its start (as ``control.exit_room_m`` / ``exit_slow_m_s``).
    exit_room_m: float = 12.5
    exit_slow_m_s: float = 3.0
    events: list[DeadlockEvent] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._index = self.index or ActiveAgentIndex(self.junctions.values(), self.zone_length_m)
        self._state = {j: _JunctionState() for j in self.junctions}
        #: Junctions falling quiet or deadlocked (the others have nothing to update).
        self._watched: set[str] = set()
        self._order = {jid: k for k, jid in enumerate(self._state)}
        #: incoming lane -> the junction it leads to
        self._lane_junction = {lane: jid for lane, (jid, _) in self._index.lanes.items()}
        self._box = BoxGuard(self.junctions.values(), self.exit_room_m, self.exit_slow_m_s)
        #: junction -> (lane of a standing agent, the full exit lane it waits for), per deadlock
        self._lane_waits: dict[str, set[tuple[str, str]]] = {}

    def update(self, snap: Snapshot) -> list[DeadlockEvent]:
        """Advance to ``snap``; return the deadlocks first detected at this step."""
        threshold = self.speed_threshold_m_s
        moving = (snap.speed_m_s > threshold).tolist()
        moving_inside = {
            internal_lane_junction(lane)
            for lane, m in zip(snap.lane, moving, strict=True)
            if m and lane[:1] == ":"
        }
        leads = self._index.leads(snap)
        speed = snap.speed_m_s
        new = []
        candidates = self._watched.union(leads).intersection(self._order)
        for jid in sorted(candidates, key=self._order.__getitem__):
            state = self._state[jid]
            standing = [i for i in leads.get(jid, ()) if speed[i] <= threshold]
            quiet = len(standing) >= 2 and jid not in moving_inside
            if not quiet:
                if state.open_event is not None:
                    state.open_event.end_s = snap.time_s
                    state.open_event = None
                state.quiet_since = None
                self._watched.discard(jid)
                continue
            self._watched.add(jid)
            if state.quiet_since is None:
                state.quiet_since = snap.time_s
            if state.open_event is None and snap.time_s - state.quiet_since >= self.standstill_s:
                event = DeadlockEvent(
                    jid, state.quiet_since, snap.time_s, tuple(snap.ids[i] for i in standing)
                )
                if not new:
                    self._box.observe(snap)  # which exit lanes are full, once per step
                event.waits_for = self._waits_for(snap, jid, standing)
                state.open_event = event
                self.events.append(event)
                new.append(event)
        if new:
            self._mark_cycles()
        return new

    def _waits_for(self, snap: Snapshot, jid: str, standing: list[int]) -> tuple[str, ...]:
        """The junctions behind the full exit lanes that ``standing`` agents need (the
        controller's don't-block-the-box test, on the snapshot the box guard last saw)."""
        model, out, lanes = self.junctions[jid], set(), set()
        for i in standing:
            link = model.movement(snap.lane[i], *snap.next_edges(i))
            if link is not None and not self._box.has_room(model, link.index):
                out.add(self._lane_junction.get(link.to_lane, ""))
                lanes.add((snap.lane[i], link.to_lane))
        self._lane_waits[jid] = lanes
        return tuple(sorted(out))

    def _mark_cycles(self) -> None:
        """Mark the open deadlocks whose agents' lanes wait for each other in a cycle."""
        open_events = {e.junction: e for e in self.events if e.end_s is None}
        waits = [w for jid in open_events for w in self._lane_waits.get(jid, ())]
        in_cycles = set().union(*cycles(waits))
        for jid, e in open_events.items():
            if any(lane in in_cycles for lane, _ in self._lane_waits.get(jid, ())):
                e.in_cycle = True

    @property
    def in_cycles(self) -> list[DeadlockEvent]:
        """Deadlocks that were part of a waits-for cycle across junctions (gridlocks)."""
        return [e for e in self.events if e.in_cycle]

    @property
    def unresolved(self) -> list[DeadlockEvent]:
        return [e for e in self.events if not e.resolved]
