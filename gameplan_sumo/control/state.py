"""The controller's mutable state of one junction (see ``gameplan_sumo/control/turns.py``)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..model.network import JunctionModel
from .auction import AuctionResult


@dataclass
class JunctionState:
    """Mutable per-junction state of the controller."""

    model: JunctionModel
    held: set[str] = field(default_factory=set)
    #: Released (or otherwise entered) vehicles not yet off the junction -> their link index.
    released: dict[str, int | None] = field(default_factory=dict)
    zone_entry_s: dict[str, float] = field(default_factory=dict)
    #: When each vehicle first became an active agent (lead inside the zone) [s].
    active_since: dict[str, float] = field(default_factory=dict)
    agents: frozenset[str] = frozenset()
    result: AuctionResult | None = None
    auction_id: int = -1
    #: Flowing vehicles currently slowed down to open a gap.
    slowed: set[str] = field(default_factory=set)
    #: Vehicles let go at a junction upstream into an approach of this one too short to stop
    #: on, not here yet -> (the movements they may take here, the junction they come from,
    #: the lane they come onto).
    committed: dict[str, tuple[tuple[int, ...], str, str]] = field(default_factory=dict)
    last_progress_s: float = 0.0
