"""Deadlock detection at junctions, from observed snapshots only (pure, no SUMO).

A junction is deadlocked when at least two of its active agents (lead vehicles inside the
control zone) have stood still for ``standstill_s`` while no vehicle moved on the junction
itself (its internal lanes). This follows ``docs/experiment-design.md``: 10 s in episodes,
30 s in flows. Each deadlock is one :class:`DeadlockEvent`, from the moment the junction
fell quiet until something crosses again (``end_s`` is None if it never did).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..model.agents import ActiveAgentIndex
from ..model.network import JunctionModel, internal_lane_junction
from ..model.snapshot import Snapshot


@dataclass
class DeadlockEvent:
    junction: str
    start_s: float
    detected_s: float
    vehicles: tuple[str, ...]
    end_s: float | None = None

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
    events: list[DeadlockEvent] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._index = self.index or ActiveAgentIndex(self.junctions.values(), self.zone_length_m)
        self._state = {j: _JunctionState() for j in self.junctions}
        #: Junctions falling quiet or deadlocked (the others have nothing to update).
        self._watched: set[str] = set()
        self._order = {jid: k for k, jid in enumerate(self._state)}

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
                state.open_event = event
                self.events.append(event)
                new.append(event)
        return new

    @property
    def unresolved(self) -> list[DeadlockEvent]:
        return [e for e in self.events if not e.resolved]
