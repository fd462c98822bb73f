"""Flowing traffic at a controlled junction (a roundabout's ring, a highway's main road):
never held, only slowed to open a gap, and joined only through a gap (pure)."""

from __future__ import annotations

import math

from ..model.commands import Command, SetSpeed
from ..model.network import JunctionModel
from ..model.snapshot import Snapshot
from .settings import ControlConfig
from .state import STANDING_M_S, Mover
from .timing import earliest_flowing_s

#: A flowing vehicle that must stop for one standing in the box brakes at this rate at most
#: [m/s^2] (SUMO's passenger car: 4.5) and stops this far before the stop line [m].
STOP_DECEL_M_S2 = 3.0
STOP_SHORT_M = 1.0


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
        mover: Mover | None = None,
    ) -> bool:
        """No vehicle on a conflicting flowing lane, or on its way there along the lanes
        upstream (``JunctionModel.upstream``, across other junctions), meets the vehicle let
        go now on movement ``link``. Where their paths cross (known geometry, and ``mover``
        giving its time bounds) they must never be at the crossing together (one past it
        ``clearance_margin_s`` before the other can get there, ``control/timing.py``);
        otherwise (a merge) a flowing vehicle must not reach the junction within
        ``merge_gap_s`` [s] of it, which gets there between ``arrives_s`` [s] from now."""
        pos = snap.lane_pos_m
        for lane in model.flowing_lanes:
            length = self._stop_line_m[lane]
            for i in on_lanes.get(lane, ()):
                other = model.movement(snap.lane[i], *snap.next_edges(i))
                if link is not None and other is not None and not model.conflict(link, other.index):
                    continue
                others = [other.index] if other is not None else self._from(model, lane)
                if self._meets(model, link, others, length - pos[i], snap, i, mover, arrives_s):
                    return False
        if not model.upstream:
            return True
        by_lane = self._by_lane(snap)
        nxt = snap.next_edge
        for up in model.upstream:
            found = by_lane.get(up.lane)
            if not found or (link is not None and not self._crosses(model, up.toward, link)):
                continue
            others = self._from(model, up.toward)
            for i in found:
                if nxt and nxt[i] != up.next_edge:
                    continue  # on this lane, but not on its way here
                distance = max(0.0, up.length_m - pos[i]) + up.beyond_m
                if self._meets(model, link, others, distance, snap, i, mover, arrives_s):
                    return False
        return True

    def _meets(
        self,
        model: JunctionModel,
        link: int | None,
        others: list[int],
        to_stop_line_m: float,
        snap: Snapshot,
        i: int,
        mover: Mover | None,
        arrives_s: tuple[float, float],
    ) -> bool:
        """May flowing vehicle ``i``, ``to_stop_line_m`` [m] from the stop line and taking one
        of ``others``, meet the vehicle let go on ``link``?"""
        v = float(snap.speed_m_s[i])
        foes = [o for o in others if link is not None and model.conflict(link, o)]
        crossings = [(model.crossing_at_m(link, o), model.clear_after_m(link, o), o) for o in foes]
        if mover is not None and crossings and all(a is not None for a, _, _ in crossings):
            if v < STANDING_M_S:
                return False  # standing in a queue; set off, it stops for one on the junction
            margin = self.settings.clearance_margin_s
            its = [(model.crossing_at_m(o, link), model.clear_after_m(o, link)) for o in foes]
            if any(b is None for b, _ in its):
                return True
            my_clear = max(c for _, c, _ in crossings if c is not None)
            its_at = min(b for b, _ in its if b is not None)
            if mover.clear_s(my_clear) + margin < earliest_flowing_s(to_stop_line_m + its_at, v):
                return False  # past the crossing before it can get there
            its_clear = max(c for _, c in its if c is not None)
            its_rear = to_stop_line_m + its_clear + snap.length_of(i)
            my_at = min(a for a, _, _ in crossings if a is not None)
            return its_rear / max(v, 0.1) + margin >= mover.reach_s(my_at)
        gap = self.settings.merge_gap_s
        return arrives_s[0] - gap < to_stop_line_m / max(v, 0.1) < arrives_s[1] + gap

    @staticmethod
    def _from(model: JunctionModel, lane: str) -> list[int]:
        """The movements from incoming ``lane``."""
        return [k.index for k in model.links if k.from_lane == lane]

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

    def yield_speed(self, speed_m_s: float) -> float:
        """What a flowing vehicle at ``speed_m_s`` is slowed to while it yields [m/s]."""
        s = self.settings
        return max(s.min_yield_speed_m_s, s.yield_speed_factor * speed_m_s)

    def yield_to(
        self,
        slowed: set[str],
        v: str,
        speed_m_s: float,
        must_yield: bool,
        stop_in_m: float | None = None,
    ) -> list[Command]:
        """Slow flowing vehicle ``v`` (recorded in ``slowed``) while it must yield; with
        ``stop_in_m`` [m] (its distance to the stop line, where a vehicle stands across its
        path) no faster than lets it stop before the line; restore its speed once it need
        not yield."""
        if must_yield:
            slowed.add(v)
            speed = self.yield_speed(speed_m_s)
            if stop_in_m is not None:
                room = max(0.0, stop_in_m - STOP_SHORT_M)
                speed = min(speed, math.sqrt(2.0 * STOP_DECEL_M_S2 * room))
            return [SetSpeed(v, speed)]
        if v in slowed:
            slowed.discard(v)
            return [SetSpeed(v, -1.0)]
        return []
