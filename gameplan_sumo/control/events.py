"""The controller's published interface: typed records of what it did, and what the
simulated drivers and the evaluation may ask of it.

The drivers' side (``gameplan_sumo.drivers.reactions``) and the run's evaluation
(``gameplan_sumo.run.records``) use only :class:`TurnOrderControl`; nothing reaches into
the controller's internal state.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

from ..model.commands import CommandRefused


@dataclass(frozen=True)
class AuctionHeld:
    """One auction: its agents' bids and turn order (lists aligned with ``order``)."""

    auction_id: int
    junction: str
    time_s: float
    strategy: str
    concurrent: bool
    #: Turn order: ``order[0]`` moves first.
    order: tuple[str, ...]
    bids: tuple[float, ...]
    #: alpha per turn.
    slot_quality: tuple[float, ...]
    #: Position-auction payments per turn.
    payments: tuple[float, ...]
    #: Vehicles released earlier and still on the junction when the auction was held.
    released_before: tuple[str, ...]


@dataclass(frozen=True)
class VehicleReleased:
    """A held agent let go in turn (or by the watchdog: ``forced``)."""

    auction_id: int
    junction: str
    vehicle: str
    time_s: float
    forced: bool


#: How a vehicle came onto a controlled junction.
EntryKind = Literal["released", "forced", "defected", "unheld"]


@dataclass(frozen=True)
class JunctionEntry:
    """A vehicle going onto a controlled junction: when it became an active agent, when it
    went [s], and how (``unheld``: flowing traffic, or a vehicle no hold reached)."""

    junction: str
    vehicle: str
    how: EntryKind
    go_s: float
    active_s: float


@dataclass(frozen=True)
class GridlockFound:
    """A waits-for cycle of lanes across junctions the controller found (first sighting) and
    began to dissolve (``gameplan_sumo/control/gridlock.py``)."""

    time_s: float
    #: The junctions the cycle's lanes lead to.
    junctions: tuple[str, ...]
    #: The queued lanes of the cycle (each an exit of one junction and approach of the next).
    lanes: tuple[str, ...]


@dataclass
class ControllerEvents:
    """Everything a controller did in one run, in the order it happened."""

    auctions: list[AuctionHeld] = field(default_factory=list)
    releases: list[VehicleReleased] = field(default_factory=list)
    entries: list[JunctionEntry] = field(default_factory=list)
    gridlocks: list[GridlockFound] = field(default_factory=list)


@runtime_checkable
class TurnOrderControl(Protocol):
    """A controller that orders turns at junctions, as its drivers and the evaluation see it:
    what a driver at a controlled junction is told (its turn, whether it is held) and what
    the controller's sensors notice (a driver who went out of turn)."""

    events: ControllerEvents
    #: Every incoming lane of a controlled junction (where drivers meet the controller).
    controlled_lanes: frozenset[str]

    @property
    def junction_ids(self) -> tuple[str, ...]: ...

    def turn_order(self, junction: str) -> tuple[str, ...]: ...

    def held_agents(self, junction: str) -> list[str]: ...

    def auction_of(self, junction: str) -> int: ...

    def movement(self, junction: str, lane: str, next_edge: str) -> int | None:
        """SUMO link index of the movement from ``lane`` to ``next_edge`` (None: unknown)."""
        ...

    def note_defection(
        self, vehicle: str, junction: str, link: int | None, now_s: float
    ) -> None: ...


@runtime_checkable
class RefusalAware(Protocol):
    """A controller that wants to know which of its commands SUMO refused."""

    def note_refused(self, refused: list[CommandRefused], now_s: float) -> None: ...
