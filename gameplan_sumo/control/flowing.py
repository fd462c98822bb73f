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
        self._lanes_of: tuple[Snapshot, dict[str, list[int]]] | None = None

    def gap_is_open(
        self,
        model: JunctionModel,
        snap: Snapshot,
        link: int | None,
        on_lanes: dict[str, list[int]],
        arrives_s: tuple[float, float] = (0.0, 0.0),
    ) -> bool:
        """No vehicle on a conflicting flowing lane, or on its way there along the lanes
        upstream (``JunctionModel.upstream``, across other junctions), would reach the
        junction within ``merge_gap_s`` [s] of the vehicle let go now on movement ``link``,
        which gets there between ``arrives_s`` [s] from now (a flowing vehicle that will have
        passed ``merge_gap_s`` before that does not close the gap)."""
        gap, pos, speed = self.settings.merge_gap_s, snap.lane_pos_m, snap.speed_m_s
        first, last = arrives_s[0] - gap, arrives_s[1] + gap
        for lane in model.flowing_lanes:
            length = self._stop_line_m[lane]
            for i in on_lanes.get(lane, ()):
                other = model.movement(snap.lane[i], *snap.next_edges(i))
                if link is not None and other is not None and not model.conflict(link, other.index):
                    continue
                if first < (length - pos[i]) / max(speed[i], 0.1) < last:
                    return False
        if not model.upstream:
            return True
        by_lane = self._by_lane(snap)
        nxt = snap.next_edge
        for up in model.upstream:
            found = by_lane.get(up.lane)
            if not found or (link is not None and not self._crosses(model, up.toward, link)):
                continue
            for i in found:
                if nxt and nxt[i] != up.next_edge:
                    continue  # on this lane, but not on its way here
                distance = max(0.0, up.length_m - pos[i]) + up.beyond_m
                if first < distance / max(speed[i], 0.1) < last:
                    return False
        return True

    def _by_lane(self, snap: Snapshot) -> dict[str, list[int]]:
        """lane -> its vehicles in ``snap`` (built once per snapshot, when a gap is asked)."""
        if self._lanes_of is None or self._lanes_of[0] is not snap:
            by_lane: dict[str, list[int]] = {}
            for i, lane in enumerate(snap.lane):
                by_lane.setdefault(lane, []).append(i)
            self._lanes_of = (snap, by_lane)
        return self._lanes_of[1]

    @staticmethod
    def _crosses(model: JunctionModel, lane: str, link: int) -> bool:
        """Does any movement from incoming ``lane`` conflict with ``link``?"""
        return any(k.from_lane == lane and model.conflict(link, k.index) for k in model.links)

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
