"""Flowing traffic at a controlled junction (a roundabout's ring, a highway's main road):
never held, only slowed to open a gap, and joined only through a gap (pure)."""

from __future__ import annotations

from ..model.commands import Command, SetSpeed
from ..model.network import JunctionModel
from ..model.snapshot import Snapshot
from .settings import ControlConfig


class FlowingTraffic:
    """Gaps in, and yielding of, the flowing lanes of the controlled junctions."""

    def __init__(self, settings: ControlConfig, stop_line_m: dict[str, float]) -> None:
        self.settings = settings
        #: incoming lane -> its stop line (the lane's length) [m]
        self._stop_line_m = stop_line_m

    def gap_is_open(
        self,
        model: JunctionModel,
        snap: Snapshot,
        link: int | None,
        on_lanes: dict[str, list[int]],
    ) -> bool:
        """No vehicle on a conflicting flowing lane would reach the junction within
        ``merge_gap_s`` [s] of a release now of movement ``link``."""
        for lane in model.flowing_lanes:
            length = self._stop_line_m[lane]
            for i in on_lanes.get(lane, ()):
                other = model.movement(snap.lane[i], *snap.next_edges(i))
                if link is not None and other is not None and not model.conflict(link, other.index):
                    continue
                distance = length - snap.lane_pos_m[i]
                if distance < self.settings.merge_gap_s * max(snap.speed_m_s[i], 0.1):
                    return False
        return True

    def yield_to(
        self, slowed: set[str], v: str, speed_m_s: float, must_yield: bool
    ) -> list[Command]:
        """Slow flowing vehicle ``v`` (recorded in ``slowed``) while it must yield; restore its
        speed once it need not."""
        s = self.settings
        if must_yield:
            slowed.add(v)
            return [SetSpeed(v, max(s.min_yield_speed_m_s, s.yield_speed_factor * speed_m_s))]
        if v in slowed:
            slowed.discard(v)
            return [SetSpeed(v, -1.0)]
        return []
